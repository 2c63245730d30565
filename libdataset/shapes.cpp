#include "xyolo/dataset/shapes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

#include <assimp/material.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/dataset.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {

Mesh make_sphere(double radius, int rings, int segments, const MeshMaterial& material) {
  if (!(radius > 0) || rings < 2 || segments < 3)
    throw std::invalid_argument("make_sphere: radius > 0, rings >= 2 and segments >= 3");
  Mesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) {  // the seam's column is repeated, for its UVs
      const double theta = CV_PI * i / rings, phi = 2 * CV_PI * j / segments;
      const cv::Vec3f n(float(std::sin(theta) * std::cos(phi)),
                        float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
      m.positions.push_back(n * float(radius));
      m.normals.push_back(n);
      m.uvs.push_back({float(j) / segments, 1 - float(i) / rings});
    }
  const int row = segments + 1;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * row + j, b = a + 1, c = a + row, d = c + 1;
      if (i > 0) m.triangles.push_back({a, c, b});
      if (i < rings - 1) m.triangles.push_back({b, c, d});
    }
  m.triangle_material.assign(m.triangles.size(), 0);
  m.materials = {material};
  return m;
}

namespace {

// The faces of a truncated icosahedron as planes: unit normal and distance from the centre.
struct FacePlane {
  cv::Vec3d normal;
  double distance;
  bool pentagon;
};

std::vector<FacePlane> truncated_icosahedron_faces() {
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::vector<cv::Vec3d> v;  // the icosahedron: edge length 2
  for (double s : {-1.0, 1.0})
    for (double t : {-g, g}) v.insert(v.end(), {{0, s, t}, {s, t, 0}, {t, 0, s}});
  // Cutting each corner a third of the way along its edges leaves a pentagon around each corner
  // and a hexagon on each face; the planes' distances follow from the cut points.
  std::vector<FacePlane> faces;
  const double norm2 = v[0].dot(v[0]);
  for (const cv::Vec3d& corner : v)  // a cut point (2 c + neighbour) / 3; c . neighbour = |c|^2 - 2
    faces.push_back({cv::normalize(corner), (3 * norm2 - 2) / (3 * std::sqrt(norm2)), true});
  const auto is_edge = [&](size_t a, size_t b) {
    return std::abs(cv::norm(v[a] - v[b]) - 2) < 1e-9;
  };
  for (size_t a = 0; a < v.size(); ++a)
    for (size_t b = a + 1; b < v.size(); ++b)
      for (size_t c = b + 1; c < v.size(); ++c)
        if (is_edge(a, b) && is_edge(b, c) && is_edge(a, c)) {
          const cv::Vec3d n = cv::normalize(v[a] + v[b] + v[c]);
          faces.push_back({n, ((2 * v[a] + v[b]) / 3).dot(n), false});
        }
  return faces;  // 12 pentagons, 20 hexagons
}

}  // namespace

cv::Mat football_texture(int width) {
  if (width < 8) throw std::invalid_argument("football_texture: width below 8");
  const std::vector<FacePlane> faces = truncated_icosahedron_faces();
  cv::Mat texture(width / 2, width, CV_8UC3);
  const double seam = 0.012;  // of the ray's parameter: a seam a little over 1% of the radius
  for (int row = 0; row < texture.rows; ++row)
    for (int col = 0; col < texture.cols; ++col) {
      const double theta = CV_PI * (row + 0.5) / texture.rows;
      const double phi = 2 * CV_PI * (col + 0.5) / texture.cols;
      const cv::Vec3d ray(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                          std::cos(theta));
      // The ray meets the face whose plane it reaches first: the largest (ray . n) / distance.
      double best = -1, second = -1;
      bool pentagon = false;
      for (const FacePlane& f : faces) {
        const double reach = ray.dot(f.normal) / f.distance;
        if (reach > best)
          second = best, best = reach, pentagon = f.pentagon;
        else if (reach > second)
          second = reach;
      }
      const bool on_seam = (best - second) / best < seam;
      const uchar grey = on_seam ? 70 : pentagon ? 25 : 240;
      texture.at<cv::Vec3b>(row, col) = {grey, grey, grey};
    }
  return texture;
}

Mesh make_football(double diameter) {
  MeshMaterial leather{"football", {1, 1, 1}, football_texture(1024), {}};
  build_mipmaps(leather);
  return make_sphere(diameter / 2, 24, 48, leather);
}

Mesh make_cylinder(double radius, double length, int segments, const MeshMaterial& material) {
  if (!(radius > 0) || !(length > 0) || segments < 3)
    throw std::invalid_argument("make_cylinder: radius, length > 0 and segments >= 3");
  Mesh m;
  const auto add = [&](cv::Vec3f p, cv::Vec3f n, cv::Vec2f uv) {
    m.positions.push_back(p), m.normals.push_back(n), m.uvs.push_back(uv);
    return int(m.positions.size()) - 1;
  };
  for (int j = 0; j <= segments; ++j) {
    const double phi = 2 * CV_PI * j / segments;
    const cv::Vec3f n(float(std::cos(phi)), float(std::sin(phi)), 0);
    add(n * float(radius), n, {float(j) / segments, 0});
    add(n * float(radius) + cv::Vec3f(0, 0, float(length)), n, {float(j) / segments, 1});
  }
  for (int j = 0; j < segments; ++j) {
    const int a = 2 * j, b = a + 1, c = a + 2, d = a + 3;
    m.triangles.push_back({a, c, b}), m.triangles.push_back({b, c, d});
  }
  for (const float z : {0.f, float(length)}) {  // the caps: a fan around their centre
    const cv::Vec3f n(0, 0, z > 0 ? 1.f : -1.f);
    const int centre = add({0, 0, z}, n, {0.5f, 0.5f});
    for (int j = 0; j <= segments; ++j) {
      const double phi = 2 * CV_PI * j / segments;
      add({float(radius * std::cos(phi)), float(radius * std::sin(phi)), z}, n,
          {0.5f + 0.5f * float(std::cos(phi)), 0.5f + 0.5f * float(std::sin(phi))});
      if (j > 0) m.triangles.push_back({centre, centre + j, centre + j + 1});
    }
  }
  m.triangle_material.assign(m.triangles.size(), 0);
  m.materials = {material};
  return m;
}

Mesh make_box(const cv::Vec3f& lo, const cv::Vec3f& hi, const MeshMaterial& material) {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {  // one face: 4 corners with the face's normal
      cv::Vec3f n(0, 0, 0);
      n[axis] = side ? 1.f : -1.f;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3, first = int(m.positions.size());
      for (int k = 0; k < 4; ++k) {
        cv::Vec3f p;
        p[axis] = side ? hi[axis] : lo[axis];
        p[u] = (k == 1 || k == 2) ? hi[u] : lo[u];
        p[v] = k >= 2 ? hi[v] : lo[v];
        m.positions.push_back(p), m.normals.push_back(n);
        m.uvs.push_back({float(k == 1 || k == 2), float(k >= 2)});
      }
      m.triangles.push_back({first, first + 1, first + 2});
      m.triangles.push_back({first, first + 2, first + 3});
    }
  m.triangle_material.assign(m.triangles.size(), 0);
  m.materials = {material};
  return m;
}

void transform_mesh(Mesh& mesh, const cv::Matx44d& transform) {
  const cv::Matx33d normal_matrix = linear_part(transform).inv().t();  // normals: inverse transpose
  for (cv::Vec3f& p : mesh.positions) p = cv::Vec3f(transform_point(transform, p));
  for (cv::Vec3f& n : mesh.normals) n = cv::Vec3f(cv::normalize(normal_matrix * cv::Vec3d(n)));
}

void append_mesh(Mesh& whole, const Mesh& part, const cv::Matx44d& transform) {
  const int first_vertex = int(whole.positions.size());
  const int first_material = int(whole.materials.size());
  Mesh moved = part;
  transform_mesh(moved, transform);
  if (whole.uvs.size() < whole.positions.size() && !part.uvs.empty())
    whole.uvs.resize(whole.positions.size(), {0, 0});
  for (size_t v = 0; v < moved.positions.size(); ++v) {
    whole.positions.push_back(moved.positions[v]);
    whole.normals.push_back(moved.normals[v]);
    if (!whole.uvs.empty()) whole.uvs.push_back(v < part.uvs.size() ? part.uvs[v] : cv::Vec2f());
  }
  for (const cv::Vec3i& t : part.triangles)
    whole.triangles.push_back(t + cv::Vec3i(first_vertex, first_vertex, first_vertex));
  for (int m : part.triangle_material) whole.triangle_material.push_back(first_material + m);
  whole.materials.insert(whole.materials.end(), part.materials.begin(), part.materials.end());
}

Mesh make_robot(double height) {
  const MeshMaterial body{"body", {0.12f, 0.12f, 0.13f}, {}, {}};
  const MeshMaterial marker{"marker", {0.1f, 0.25f, 0.8f}, {}, {}};
  const float h = float(height);
  const auto box = [&](float x0, float y0, float z0, float x1, float y1, float z1) {
    return make_box({x0 * h, y0 * h, z0 * h}, {x1 * h, y1 * h, z1 * h}, body);
  };
  // Proportions of a kid-size humanoid, in units of its height.
  Mesh robot = box(-0.14f, -0.06f, 0.00f, -0.02f, 0.12f, 0.03f);  // left foot
  append_mesh(robot, box(0.02f, -0.06f, 0.00f, 0.14f, 0.12f, 0.03f), cv::Matx44d::eye());
  append_mesh(robot, box(-0.12f, -0.04f, 0.03f, -0.04f, 0.04f, 0.45f), cv::Matx44d::eye());
  append_mesh(robot, box(0.04f, -0.04f, 0.03f, 0.12f, 0.04f, 0.45f), cv::Matx44d::eye());
  append_mesh(robot, box(-0.15f, -0.07f, 0.45f, 0.15f, 0.07f, 0.80f), cv::Matx44d::eye());
  append_mesh(robot, box(-0.22f, -0.04f, 0.42f, -0.15f, 0.04f, 0.78f), cv::Matx44d::eye());
  append_mesh(robot, box(0.15f, -0.04f, 0.42f, 0.22f, 0.04f, 0.78f), cv::Matx44d::eye());
  append_mesh(robot, box(-0.08f, -0.07f, 0.82f, 0.08f, 0.07f, 1.00f), cv::Matx44d::eye());
  append_mesh(
      robot, make_box({-0.1f * h, 0.07f * h, 0.55f * h}, {0.1f * h, 0.075f * h, 0.72f * h}, marker),
      cv::Matx44d::eye());
  // One material per name: the parts share "body", and the marker is the second.
  std::vector<MeshMaterial> materials = {body, marker};
  for (size_t t = 0; t < robot.triangle_material.size(); ++t)
    robot.triangle_material[t] =
        robot.materials[size_t(robot.triangle_material[t])].name == "marker";
  robot.materials = materials;
  return robot;
}

Mesh make_field(const FieldSpec& s, const cv::Vec3f& grass_rgb, double stripe_contrast,
                uint64_t seed) {
  const double total_x = s.length + 2 * s.border, total_y = s.width + 2 * s.border;
  const cv::Size size(int(std::lround(total_x * s.texels_per_metre)),
                      int(std::lround(total_y * s.texels_per_metre)));
  if (size.width < 8 || size.height < 8 || !(s.cell > 0))
    throw std::invalid_argument("make_field: the field is smaller than 8 texels or cell <= 0");
  // The texture: field x runs right, field y up (row 0 is the far side, y = +total_y / 2).
  cv::Mat grass(size, CV_32FC3);
  cv::RNG(seed).fill(grass, cv::RNG::NORMAL, 0, 6);  // the grain of the turf
  const double stripe = s.length / 18;               // mowing stripes across the field
  for (int row = 0; row < size.height; ++row)
    for (int col = 0; col < size.width; ++col) {
      const double x = col / s.texels_per_metre - total_x / 2;
      const float light = 1 + float(stripe_contrast) * (int(std::floor(x / stripe)) % 2 ? 1 : -1);
      for (int k = 0; k < 3; ++k)
        grass.at<cv::Vec3f>(row, col)[k] += 255 * grass_rgb[2 - k] * light;
    }
  cv::Mat texture;
  grass.convertTo(texture, CV_8UC3);
  const double ppm = s.texels_per_metre;
  const auto at = [&](double x, double y) {  // field metres to texture pixels, 16x sub-pixel
    return cv::Point(int(std::lround((x + total_x / 2) * ppm * 16)),
                     int(std::lround((total_y / 2 - y) * ppm * 16)));
  };
  const cv::Scalar white(235, 240, 238);
  const int thickness = std::max(1, int(std::lround(s.line_width * ppm)));
  const auto line = [&](double x0, double y0, double x1, double y1) {
    cv::line(texture, at(x0, y0), at(x1, y1), white, thickness, cv::LINE_AA, 4);
  };
  const auto rectangle = [&](double x0, double y0, double x1, double y1) {
    line(x0, y0, x1, y0), line(x1, y0, x1, y1), line(x1, y1, x0, y1), line(x0, y1, x0, y0);
  };
  const double hl = s.length / 2, hw = s.width / 2;
  rectangle(-hl, -hw, hl, hw);
  line(0, -hw, 0, hw);
  cv::circle(texture, at(0, 0), int(std::lround(s.centre_circle_diameter / 2 * ppm * 16)), white,
             thickness, cv::LINE_AA, 4);
  for (const double side : {-1.0, 1.0}) {
    rectangle(side * hl, -s.goal_area_width / 2, side * (hl - s.goal_area_length),
              s.goal_area_width / 2);
    rectangle(side * hl, -s.penalty_area_width / 2, side * (hl - s.penalty_area_length),
              s.penalty_area_width / 2);
    const double mark = side * (hl - s.penalty_mark_distance), arm = 0.05;
    line(mark - arm, 0, mark + arm, 0), line(mark, -arm, mark, arm);
  }
  line(-0.05, 0, 0.05, 0);  // the centre mark
  MeshMaterial turf{"field", {1, 1, 1}, texture, {}};
  build_mipmaps(turf);
  // The grid.
  Mesh m;
  const int nx = std::max(1, int(std::ceil(total_x / s.cell)));
  const int ny = std::max(1, int(std::ceil(total_y / s.cell)));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const float u = float(i) / nx, v = float(j) / ny;
      m.positions.push_back({float((u - 0.5) * total_x), float((v - 0.5) * total_y), 0});
      m.normals.push_back({0, 0, 1});
      m.uvs.push_back({u, v});
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      m.triangles.push_back({a, b, d}), m.triangles.push_back({a, d, c});
    }
  m.triangle_material.assign(m.triangles.size(), 0);
  m.materials = {turf};
  return m;
}

void fit_to_size(Mesh& mesh, const cv::Matx44d& transform, double size, bool by_height) {
  transform_mesh(mesh, transform);
  const cv::Vec3f lo = mesh.lowest(), hi = mesh.highest(), extent = hi - lo;
  const double largest = by_height ? extent[2] : std::max({extent[0], extent[1], extent[2]});
  if (!(largest > 0)) throw std::invalid_argument("fit_to_size: the mesh has no extent");
  const float scale = float(size / largest);
  const cv::Vec3f base((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2,
                       by_height ? lo[2] : (lo[2] + hi[2]) / 2);
  for (cv::Vec3f& p : mesh.positions) p = (p - base) * scale;
}

cv::Matx44d y_up_to_z_up() {
  return cv::Matx44d(1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1);  // (x, y, z) -> (x, -z, y)
}

namespace {

// One assimp mesh per material: assimp (and glTF) give each primitive a single material.
aiMesh* assimp_part(const Mesh& mesh, int material, const cv::Matx33d& rotation) {
  std::vector<int> remap(mesh.positions.size(), -1);
  std::vector<int> used;
  std::vector<cv::Vec3i> triangles;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.triangle_material[t] != material) continue;
    cv::Vec3i tri;
    for (int k = 0; k < 3; ++k) {
      int& index = remap[size_t(mesh.triangles[t][k])];
      if (index < 0) index = int(used.size()), used.push_back(mesh.triangles[t][k]);
      tri[k] = index;
    }
    triangles.push_back(tri);
  }
  if (triangles.empty()) return nullptr;
  auto* part = new aiMesh;
  part->mMaterialIndex = unsigned(material);
  part->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  part->mNumVertices = unsigned(used.size());
  part->mVertices = new aiVector3D[used.size()];
  part->mNormals = new aiVector3D[used.size()];
  if (!mesh.uvs.empty()) {
    part->mTextureCoords[0] = new aiVector3D[used.size()];
    part->mNumUVComponents[0] = 2;
  }
  for (size_t k = 0; k < used.size(); ++k) {
    const size_t v = size_t(used[k]);
    const cv::Vec3d p = rotation * cv::Vec3d(mesh.positions[v]);
    const cv::Vec3d n = rotation * cv::Vec3d(mesh.normals[v]);
    part->mVertices[k] = aiVector3D(float(p[0]), float(p[1]), float(p[2]));
    part->mNormals[k] = aiVector3D(float(n[0]), float(n[1]), float(n[2]));
    if (!mesh.uvs.empty())
      part->mTextureCoords[0][k] = aiVector3D(mesh.uvs[v][0], mesh.uvs[v][1], 0);
  }
  part->mNumFaces = unsigned(triangles.size());
  part->mFaces = new aiFace[triangles.size()];
  for (size_t t = 0; t < triangles.size(); ++t) {
    part->mFaces[t].mNumIndices = 3;
    part->mFaces[t].mIndices = new unsigned[3]{unsigned(triangles[t][0]), unsigned(triangles[t][1]),
                                               unsigned(triangles[t][2])};
  }
  return part;
}

aiMaterial* assimp_material(const MeshMaterial& m, const std::string& texture_file) {
  auto* material = new aiMaterial;
  const aiString name(m.name.empty() ? std::string("material") : m.name);
  material->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor4D colour(m.diffuse[0], m.diffuse[1], m.diffuse[2], 1);
  material->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
  material->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
  if (!texture_file.empty()) {
    const aiString file(texture_file);
    material->AddProperty(&file, AI_MATKEY_TEXTURE_DIFFUSE(0));
  }
  return material;
}

}  // namespace

void write_gltf(const Mesh& mesh, const std::string& path) {
  const fs::path out = fs::absolute(path);
  if (out.extension() != ".gltf") throw std::invalid_argument(path + ": expected a .gltf name");
  const fs::path temporary = temporary_sibling(out.string(), "partial");
  fs::remove_all(temporary);
  fs::create_directories(temporary);
  const std::string stem = out.stem().string();
  std::vector<std::string> files = {stem + ".bin"};
  try {
    aiScene scene;  // owns everything below; its destructor frees it
    scene.mNumMaterials = unsigned(mesh.materials.size());
    scene.mMaterials = new aiMaterial*[mesh.materials.size()];
    for (size_t k = 0; k < mesh.materials.size(); ++k) {
      std::string texture;
      if (!mesh.materials[k].texture.empty()) {
        texture = stem + "_" + std::to_string(k) + ".png";
        if (!cv::imwrite((temporary / texture).string(), mesh.materials[k].texture))
          throw std::runtime_error("cannot write " + texture);
        files.push_back(texture);
      }
      scene.mMaterials[k] = assimp_material(mesh.materials[k], texture);
    }
    const cv::Matx33d rotation = linear_part(y_up_to_z_up().inv());
    std::vector<aiMesh*> parts;
    for (int k = 0; k < int(mesh.materials.size()); ++k)
      if (aiMesh* part = assimp_part(mesh, k, rotation)) parts.push_back(part);
    scene.mNumMeshes = unsigned(parts.size());
    scene.mMeshes = new aiMesh*[parts.size()];
    std::copy(parts.begin(), parts.end(), scene.mMeshes);
    scene.mRootNode = new aiNode("root");
    scene.mRootNode->mNumMeshes = unsigned(parts.size());
    scene.mRootNode->mMeshes = new unsigned[parts.size()];
    for (size_t k = 0; k < parts.size(); ++k) scene.mRootNode->mMeshes[k] = unsigned(k);
    Assimp::Exporter exporter;
    if (exporter.Export(&scene, "gltf2", (temporary / (stem + ".gltf")).string()) != AI_SUCCESS)
      throw std::runtime_error(std::string("assimp: ") + exporter.GetErrorString());
    for (const std::string& f : files) fs::rename(temporary / f, out.parent_path() / f);
    fs::rename(temporary / (stem + ".gltf"), out);  // last: the mesh appears whole
    fs::remove_all(temporary);
  } catch (const std::exception& e) {
    fs::remove_all(temporary);
    throw std::runtime_error("cannot write " + out.string() + ": " + e.what());
  }
}

}  // namespace xyolo::dataset
