#include "xyolo/dataset/mesh.h"

#include <algorithm>
#include <filesystem>
#include <limits>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/error.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {
namespace {

// A material's diffuse texture: a file beside the mesh, or one embedded in it (GLB: "*0").
cv::Mat read_texture(const aiScene& scene, const aiMaterial& material, const fs::path& mesh_file) {
  aiString name;
  if (material.GetTexture(aiTextureType_DIFFUSE, 0, &name) != AI_SUCCESS) return {};
  if (const aiTexture* embedded = scene.GetEmbeddedTexture(name.C_Str())) {
    if (embedded->mHeight != 0) {  // raw BGRA texels
      cv::Mat bgra(int(embedded->mHeight), int(embedded->mWidth), CV_8UC4, embedded->pcData);
      cv::Mat bgr;
      cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
      return bgr;
    }
    const cv::Mat bytes(1, int(embedded->mWidth), CV_8U, embedded->pcData);  // a PNG or JPEG
    cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
    if (decoded.empty())
      throw InputError({mesh_file.string(), 0}, "its embedded texture cannot be decoded");
    return decoded;
  }
  const fs::path path = mesh_file.parent_path() / name.C_Str();
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (image.empty())
    throw InputError({mesh_file.string(), 0},
                     "texture " + path.string() + " is missing or not an image");
  return image;
}

MeshMaterial read_material(const aiScene& scene, const aiMaterial& material,
                           const fs::path& mesh_file) {
  MeshMaterial m;
  aiString name;
  if (material.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
  aiColor4D colour;
  if (material.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS)
    m.diffuse = {colour.r, colour.g, colour.b};
  m.texture = read_texture(scene, material, mesh_file);
  build_mipmaps(m);
  return m;
}

// Appends every mesh of `node` and its children, each vertex moved by the nodes' transforms.
void bake(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, Mesh& out) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  aiMatrix3x3 rotation(transform);
  rotation.Inverse().Transpose();  // normals move by the inverse transpose
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    const int first = int(out.positions.size());
    const bool has_uvs = mesh.HasTextureCoords(0);
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out.positions.push_back({p.x, p.y, p.z});
      aiVector3D n = mesh.HasNormals() ? rotation * mesh.mNormals[v] : aiVector3D(0, 0, 1);
      n.Normalize();
      out.normals.push_back({n.x, n.y, n.z});
      if (has_uvs || !out.uvs.empty()) {  // one UV per vertex once any mesh has them
        out.uvs.resize(out.positions.size() - 1, {0, 0});
        out.uvs.push_back(has_uvs
                              ? cv::Vec2f(mesh.mTextureCoords[0][v].x, mesh.mTextureCoords[0][v].y)
                              : cv::Vec2f(0, 0));
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines (Triangulate made the rest)
      out.triangles.push_back({first + int(face.mIndices[0]), first + int(face.mIndices[1]),
                               first + int(face.mIndices[2])});
      out.triangle_material.push_back(int(mesh.mMaterialIndex));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) bake(scene, *node.mChildren[c], transform, out);
}

}  // namespace

namespace {

// The corner of the box around `points` that `pick` chooses axis by axis, from `start`.
template <typename Pick>
cv::Vec3f box_corner(const std::vector<cv::Vec3f>& points, float start, Pick pick) {
  cv::Vec3f corner(start, start, start);
  for (const cv::Vec3f& p : points)
    for (int i = 0; i < 3; ++i) corner[i] = pick(corner[i], p[i]);
  return corner;
}

}  // namespace

cv::Vec3f Mesh::lowest() const {
  return box_corner(positions, std::numeric_limits<float>::max(),
                    [](float a, float b) { return std::min(a, b); });
}

cv::Vec3f Mesh::highest() const {
  return box_corner(positions, std::numeric_limits<float>::lowest(),
                    [](float a, float b) { return std::max(a, b); });
}

cv::Matx33d linear_part(const cv::Matx44d& m) {
  return cv::Matx33d(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1),
                     m(2, 2));
}

cv::Vec3d transform_point(const cv::Matx44d& transform, const cv::Vec3f& p) {
  const cv::Vec4d w = transform * cv::Vec4d(p[0], p[1], p[2], 1);
  return {w[0], w[1], w[2]};
}

void build_mipmaps(MeshMaterial& material) {
  material.mipmaps.clear();
  if (material.texture.empty()) return;
  // Float RGB texels: the sampler reads them without converting (1.6x faster than 8-bit BGR).
  cv::Mat rgb;
  cv::cvtColor(material.texture, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, 1 / 255.0);
  material.mipmaps.push_back(rgb);
  while (material.mipmaps.back().cols > 1 || material.mipmaps.back().rows > 1) {
    const cv::Mat& above = material.mipmaps.back();
    cv::Mat half;
    cv::resize(above, half, {std::max(1, above.cols / 2), std::max(1, above.rows / 2)}, 0, 0,
               cv::INTER_AREA);
    material.mipmaps.push_back(half);
  }
}

Mesh load_mesh(const std::string& path) {
  if (!fs::is_regular_file(path)) throw InputError({path, 0}, "no such mesh file");
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                  aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode)
    throw InputError({path, 0},
                     std::string("not a mesh assimp can read: ") + importer.GetErrorString());
  Mesh mesh;
  bake(*scene, *scene->mRootNode, aiMatrix4x4(), mesh);
  if (mesh.triangles.empty()) throw InputError({path, 0}, "the file holds no triangles");
  for (unsigned m = 0; m < scene->mNumMaterials; ++m)
    mesh.materials.push_back(read_material(*scene, *scene->mMaterials[m], fs::path(path)));
  if (mesh.materials.empty()) mesh.materials.push_back({});
  for (int& m : mesh.triangle_material)
    if (m < 0 || m >= int(mesh.materials.size())) m = 0;
  return mesh;
}

}  // namespace xyolo::dataset
