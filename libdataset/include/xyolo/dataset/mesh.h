// 3-D meshes for synthetic scenes (issue 16), loaded with assimp: OBJ, glTF/GLB, STL, PLY, FBX and
// the other formats assimp reads. A file's meshes are baked into one triangle list, in the file's
// units, with its node transforms applied; materials keep their diffuse colour and texture.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace xyolo::dataset {

struct MeshMaterial {
  std::string name;
  cv::Vec3f diffuse{0.8f, 0.8f, 0.8f};  // RGB in [0, 1]
  cv::Mat texture;                      // CV_8UC3, BGR; empty when the material has none
  // The texture as RGB floats in [0, 1], then each level halved (area-averaged) down to 1x1, for
  // filtered sampling at any distance. load_mesh builds them; a material made in code calls
  // build_mipmaps().
  std::vector<cv::Mat> mipmaps;
};

void build_mipmaps(MeshMaterial& material);

struct Mesh {
  std::vector<cv::Vec3f> positions, normals;  // per vertex
  std::vector<cv::Vec2f> uvs;                 // per vertex; empty when the file has none
  std::vector<cv::Vec3i> triangles;           // vertex indices
  std::vector<int> triangle_material;         // index into materials, per triangle
  std::vector<MeshMaterial> materials;        // at least one

  // The corners of the axis-aligned box around every vertex.
  cv::Vec3f lowest() const;
  cv::Vec3f highest() const;
};

// The rotation and scale of a 4x4 placement (its upper-left 3x3), and a vertex moved by it.
cv::Matx33d linear_part(const cv::Matx44d& transform);
cv::Vec3d transform_point(const cv::Matx44d& transform, const cv::Vec3f& p);

// Reads a mesh file. A file assimp cannot read, a file without triangles, or a texture that is
// missing throws InputError naming the file and assimp's reason.
Mesh load_mesh(const std::string& path);

}  // namespace xyolo::dataset
