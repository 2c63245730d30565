#include "xyolo/dataset/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace xyolo::dataset {

double CameraProfile::focal_px() const {
  return width / 2.0 / std::tan(horizontal_fov_deg * CV_PI / 360.0);
}

CameraPose CameraPose::look_at(const cv::Vec3d& eye, const cv::Vec3d& target,
                               const cv::Vec3d& down) {
  const cv::Vec3d forward = cv::normalize(target - eye);
  const cv::Vec3d right = cv::normalize(down.cross(forward));
  if (!(cv::norm(right) > 0)) throw std::invalid_argument("look_at: `down` is along the view");
  const cv::Vec3d below =
      forward.cross(right);  // the camera's y axis, as close to `down` as can be
  CameraPose pose;
  pose.world_to_camera = cv::Matx33d(right[0], right[1], right[2], below[0], below[1], below[2],
                                     forward[0], forward[1], forward[2]);
  pose.position = eye;
  return pose;
}

cv::Vec3d CameraPose::to_camera(const cv::Vec3d& world) const {
  return world_to_camera * (world - position);
}

namespace {

cv::Point2d pixel_of(const CameraProfile& camera, const cv::Vec3d& c) {
  const double x = c[0] / c[2], y = c[1] / c[2], r2 = x * x + y * y;
  const double radial = 1 + camera.k1 * r2 + camera.k2 * r2 * r2, f = camera.focal_px();
  return {camera.width / 2.0 + f * x * radial, camera.height / 2.0 + f * y * radial};
}

double edge(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

cv::Vec3f texel(const cv::Mat& texture, cv::Vec2f uv) {
  const float u = uv[0] - std::floor(uv[0]), v = uv[1] - std::floor(uv[1]);  // repeat
  const int x = std::clamp(int(u * texture.cols), 0, texture.cols - 1);
  const int y = std::clamp(int((1 - v) * texture.rows), 0, texture.rows - 1);  // v grows upwards
  const cv::Vec3b bgr = texture.at<cv::Vec3b>(y, x);
  return {bgr[2] / 255.f, bgr[1] / 255.f, bgr[0] / 255.f};
}

}  // namespace

bool project(const CameraProfile& camera, const CameraPose& pose, const cv::Vec3d& world,
             cv::Point2d& pixel, double* depth) {
  const cv::Vec3d c = pose.to_camera(world);
  if (depth) *depth = c[2];
  if (!(c[2] > kNearPlane)) return false;
  pixel = pixel_of(camera, c);
  return true;
}

RenderTarget make_target(const CameraProfile& camera, const cv::Scalar& background_bgr) {
  if (camera.width < 1 || camera.height < 1) throw std::invalid_argument("camera size below 1");
  RenderTarget t;
  t.colour = cv::Mat(camera.height, camera.width, CV_8UC3, background_bgr);
  t.depth = cv::Mat(camera.height, camera.width, CV_32F,
                    cv::Scalar(std::numeric_limits<float>::infinity()));
  t.ids = cv::Mat(camera.height, camera.width, CV_32S, cv::Scalar(-1));
  return t;
}

namespace {

// A triangle corner as the rasteriser needs it: in camera space, with its world normal and UV.
struct Corner {
  cv::Vec3d camera;
  cv::Vec3d normal;
  cv::Vec2f uv;
};

Corner between(const Corner& a, const Corner& b, double t) {
  return {a.camera + t * (b.camera - a.camera), a.normal + t * (b.normal - a.normal),
          a.uv + float(t) * (b.uv - a.uv)};
}

// The part of a triangle in front of the near plane (Sutherland-Hodgman against z = near): 0, 3
// or 4 corners. Cut in camera space, before projection, so the attributes interpolate linearly.
std::vector<Corner> in_front(const Corner (&t)[3]) {
  std::vector<Corner> kept;
  for (int i = 0; i < 3; ++i) {
    const Corner &a = t[i], &b = t[(i + 1) % 3];
    const bool a_in = a.camera[2] > kNearPlane, b_in = b.camera[2] > kNearPlane;
    if (a_in) kept.push_back(a);
    if (a_in != b_in)
      kept.push_back(between(a, b, (kNearPlane - a.camera[2]) / (b.camera[2] - a.camera[2])));
  }
  return kept;
}

struct Surface {
  const MeshMaterial& material;
  bool textured;
  int id;
  const cv::Vec3d& sun;
  const Light& light;
};

// One triangle whose corners are all in front of the camera, into the target.
void rasterize(const Corner& ca, const Corner& cb, const Corner& cc, const Surface& s,
               const CameraProfile& camera, RenderTarget& target) {
  const cv::Point2d a = pixel_of(camera, ca.camera), b = pixel_of(camera, cb.camera),
                    c = pixel_of(camera, cc.camera);
  const double z[3] = {ca.camera[2], cb.camera[2], cc.camera[2]};
  const double area = edge(a, b, c);
  if (!(std::fabs(area) >= 1e-12)) return;
  const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
  const int x1 = std::min(camera.width - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
  const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
  const int y1 = std::min(camera.height - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const cv::Point2d p(x + 0.5, y + 0.5);
      // Barycentric weights, positive inside for either winding (both faces are drawn).
      const double wa = edge(b, c, p) / area, wb = edge(c, a, p) / area, wc = edge(a, b, p) / area;
      if (wa < 0 || wb < 0 || wc < 0) continue;
      // Perspective-correct: interpolate 1/z and attributes / z.
      const double depth = 1 / (wa / z[0] + wb / z[1] + wc / z[2]);
      float& nearest = target.depth.at<float>(y, x);
      if (!(depth < nearest)) continue;
      const double pa = wa / z[0] * depth, pb = wb / z[1] * depth, pc = wc / z[2] * depth;
      const cv::Vec3d n = cv::normalize(pa * ca.normal + pb * cb.normal + pc * cc.normal);
      const double shade = s.light.ambient + s.light.sun * std::max(0.0, n.dot(s.sun));
      const cv::Vec3f rgb =
          s.textured
              ? texel(s.material.texture, float(pa) * ca.uv + float(pb) * cb.uv + float(pc) * cc.uv)
              : s.material.diffuse;
      nearest = float(depth);
      target.ids.at<int>(y, x) = s.id;
      target.colour.at<cv::Vec3b>(y, x) = {cv::saturate_cast<uchar>(255 * rgb[2] * shade),
                                           cv::saturate_cast<uchar>(255 * rgb[1] * shade),
                                           cv::saturate_cast<uchar>(255 * rgb[0] * shade)};
    }
}

}  // namespace

void draw_mesh(const Mesh& mesh, const cv::Matx44d& model_to_world, int id,
               const CameraProfile& camera, const CameraPose& pose, const Light& light,
               RenderTarget& target) {
  const cv::Vec3d sun = cv::normalize(light.towards_sun);
  const cv::Matx33d normal_matrix =
      cv::Matx33d(model_to_world(0, 0), model_to_world(0, 1), model_to_world(0, 2),
                  model_to_world(1, 0), model_to_world(1, 1), model_to_world(1, 2),
                  model_to_world(2, 0), model_to_world(2, 1), model_to_world(2, 2))
          .inv()
          .t();
  std::vector<Corner> corners(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const cv::Vec3f& p = mesh.positions[v];
    const cv::Vec4d w = model_to_world * cv::Vec4d(p[0], p[1], p[2], 1);
    corners[v].camera = pose.to_camera({w[0], w[1], w[2]});
    if (v < mesh.normals.size())
      corners[v].normal = cv::normalize(normal_matrix * cv::Vec3d(mesh.normals[v]));
    if (v < mesh.uvs.size()) corners[v].uv = mesh.uvs[v];
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const cv::Vec3i& tri = mesh.triangles[t];
    const MeshMaterial& material = mesh.materials[size_t(mesh.triangle_material[t])];
    const Surface surface{material, !material.texture.empty() && !mesh.uvs.empty(), id, sun, light};
    const Corner triangle[3] = {corners[size_t(tri[0])], corners[size_t(tri[1])],
                                corners[size_t(tri[2])]};
    if (triangle[0].camera[2] > kNearPlane && triangle[1].camera[2] > kNearPlane &&
        triangle[2].camera[2] > kNearPlane) {
      rasterize(triangle[0], triangle[1], triangle[2], surface, camera, target);
      continue;
    }
    const std::vector<Corner> kept = in_front(triangle);  // a fan of 1 or 2 triangles
    for (size_t k = 2; k < kept.size(); ++k)
      rasterize(kept[0], kept[k - 1], kept[k], surface, camera, target);
  }
}

}  // namespace xyolo::dataset
