// Meshes the project makes itself (issue 16): a football with a pentagon pattern, goal posts, a
// simple robot and a marked field, in metres with z up. write_gltf saves one as glTF 2.0 (with
// assimp), so that examples/meshes/ holds no third-party assets.
//
//   const Mesh ball = make_football(0.15);
//   write_gltf(ball, "examples/meshes/ball.gltf");  // ball.gltf, ball.bin, ball_0.png
#pragma once

#include <string>

#include "xyolo/dataset/mesh.h"

namespace xyolo::dataset {

// A sphere centred on the origin: `rings` from pole (+z) to pole, `segments` around; UVs are
// equirectangular (u with longitude, v = 1 at the +z pole), normals point outwards.
Mesh make_sphere(double radius, int rings, int segments, const MeshMaterial& material);

// The equirectangular texture of a classic football: the central projection of a truncated
// icosahedron, 12 black pentagons among 20 white hexagons, with dark seams between panels.
cv::Mat football_texture(int width);

// A football of the given diameter, textured (with mipmaps).
Mesh make_football(double diameter);

// A cylinder standing on the origin, from z = 0 to z = length, with its caps.
Mesh make_cylinder(double radius, double length, int segments, const MeshMaterial& material);

// An axis-aligned box between two corners, with flat normals.
Mesh make_box(const cv::Vec3f& lowest, const cv::Vec3f& highest, const MeshMaterial& material);

// Moves every vertex by `transform`, and its normal by the inverse transpose.
void transform_mesh(Mesh& mesh, const cv::Matx44d& transform);

// Appends `part`, moved by `transform`, to `whole` (its materials after whole's).
void append_mesh(Mesh& whole, const Mesh& part, const cv::Matx44d& transform);

// A humanoid of about `height` metres standing on the origin, facing +y: feet, legs, torso,
// arms and head in material 0 ("body"), a chest marker in material 1 ("marker").
Mesh make_robot(double height);

// The playing field on z = 0, centred on the origin, the length along x: grass with mowing
// stripes and the white lines (a textured grid of `cell` metres, so that lens distortion bends
// it). Sizes are the humanoid KidSize field's unless given.
struct FieldSpec {
  double length = 9, width = 6, border = 1;
  double line_width = 0.05, centre_circle_diameter = 1.5;
  double goal_area_length = 1, goal_area_width = 3;
  double penalty_area_length = 2, penalty_area_width = 5, penalty_mark_distance = 1.5;
  double texels_per_metre = 50, cell = 0.5;
};
Mesh make_field(const FieldSpec& spec, const cv::Vec3f& grass_rgb, double stripe_contrast,
                uint64_t seed);

// Writes the mesh as glTF 2.0 (PATH.gltf with PATH.bin, textures as PNG files beside it), with
// glTF's y up. Written under temporary names and renamed. Throws std::runtime_error when assimp
// or a write fails.
void write_gltf(const Mesh& mesh, const std::string& path);

// glTF files have y up; scenes have z up. The rotation between them.
cv::Matx44d y_up_to_z_up();

// Meshes come in any unit and place: `transform` is applied to the vertices (and normals), then
// the mesh is scaled so that its largest side (or, `by_height`, its height) is `size`, and moved
// so that its box is centred on the origin (`by_height`: its base's centre, standing on it).
void fit_to_size(Mesh& mesh, const cv::Matx44d& transform, double size, bool by_height);

}  // namespace xyolo::dataset
