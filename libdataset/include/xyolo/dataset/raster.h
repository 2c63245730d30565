// A software rasteriser for synthetic scenes (issue 16): a robot's camera (its image size, field
// of view and radial distortion), a z-buffer, Lambert plus ambient light from the sun, shadows
// cast on the ground, and trilinear (mipmapped) textures. Edges are anti-aliased by drawing at a
// multiple of the camera's size (`CameraProfile::scaled`) and reducing with `cv::INTER_AREA`, or
// more cheaply by smooth_object_edges().
//
//   const CameraProfile camera;  // a humanoid's 640x480
//   const CameraPose pose = CameraPose::look_at({0, -0.6, 0}, {0, 0, 3}, {0, -1, 0});
//   RenderTarget target = make_target(camera, cv::Scalar(40, 120, 40));
//   draw_mesh(ball, model_to_world, 1, camera, pose, Light{}, target);
//   // target.colour: the picture; target.ids: which object each pixel shows (-1: none)
#pragma once

#include <opencv2/core.hpp>

#include "xyolo/dataset/mesh.h"

namespace xyolo::dataset {

// Pinhole projection with OpenCV's radial model: for normalised coordinates (x, y) = (X/Z, Y/Z),
// r^2 = x^2 + y^2, the pixel is centre + focal * (x, y) * (1 + k1 r^2 + k2 r^4).
struct CameraProfile {
  int width = 640, height = 480;
  double horizontal_fov_deg = 60;
  double k1 = 0, k2 = 0;
  double focal_px() const;  // width / 2 / tan(fov / 2), the same in x and y
  // The same lens with `factor` times the pixels in each direction, for supersampling.
  CameraProfile scaled(int factor) const;
};

// The camera's place: OpenCV's camera axes (x right, y down, z forward).
struct CameraPose {
  cv::Matx33d world_to_camera = cv::Matx33d::eye();
  cv::Vec3d position{0, 0, 0};
  // The camera at `eye` looking at `target`; `down` is the world direction that appears downwards.
  static CameraPose look_at(const cv::Vec3d& eye, const cv::Vec3d& target, const cv::Vec3d& down);
  cv::Vec3d to_camera(const cv::Vec3d& world) const;
};

// The pixel where a world point appears and its depth (camera z); false when the point is not in
// front of the camera (z at or below `kNearPlane`).
constexpr double kNearPlane = 0.01;
bool project(const CameraProfile& camera, const CameraPose& pose, const cv::Vec3d& world,
             cv::Point2d& pixel, double* depth = nullptr);

// The inverse of the projection: the unit direction, in camera axes, of the points that appear at
// `pixel` (the lens polynomial inverted up to where it stops growing).
cv::Vec3d ray_through(const CameraProfile& camera, const cv::Point2d& pixel);

struct Light {
  cv::Vec3d towards_sun{0.3, -1, -0.4};  // world direction from the scene to the sun
  double ambient = 0.35, sun = 0.65;     // shade = ambient + sun * max(0, n . l)
};

struct RenderTarget {
  cv::Mat colour;    // CV_8UC3, BGR
  cv::Mat depth;     // CV_32F, camera z of the nearest surface; +inf where nothing was drawn
  cv::Mat ids;       // CV_32S, the object id of the nearest surface; -1 where nothing was drawn
  cv::Mat shadowed;  // CV_8U, 255 where draw_shadow darkened the pixel
};

RenderTarget make_target(const CameraProfile& camera, const cv::Scalar& background_bgr);

// Draws the mesh, placed in the world by `model_to_world`, as object `id`: the part of each
// triangle in front of the camera's near plane, depth-tested per pixel (perspective-correct),
// shaded by the light with its material's colour or texture. Textures with mipmaps are sampled
// trilinearly at the pixel's footprint; without, at the nearest texel. A pixel is covered when its
// centre is inside the triangle. Distortion moves the corners; edges stay straight between them.
void draw_mesh(const Mesh& mesh, const cv::Matx44d& model_to_world, int id,
               const CameraProfile& camera, const CameraPose& pose, const Light& light,
               RenderTarget& target);

// The same pixels and depths as draw_mesh, into target.depth and target.ids only: an object's
// silhouette for its labels, without the cost of shading and texturing.
void draw_silhouette(const Mesh& mesh, const cv::Matx44d& model_to_world, int id,
                     const CameraProfile& camera, const CameraPose& pose, RenderTarget& target);

// Cheap anti-aliasing for a scene drawn at its own size: where the id buffer changes between
// neighbours (an object's outline), the colour is blended with its 3x3 mean. Drawing at twice the
// size and reducing is the exact alternative, at about 3x the time.
void smooth_object_edges(RenderTarget& target);

// The mesh's shadow on the ground: the plane z = ground_z (world z up), drawn as object
// `ground_id`. Its triangles are projected along the sun onto that plane; the ground's pixels they
// cover lose the sun's share of their light, once however many shadows overlap. Draw the ground,
// then the shadows, then the objects. A sun at or below the horizon casts none.
void draw_shadow(const Mesh& mesh, const cv::Matx44d& model_to_world, double ground_z,
                 int ground_id, const CameraProfile& camera, const CameraPose& pose,
                 const Light& light, RenderTarget& target);

}  // namespace xyolo::dataset
