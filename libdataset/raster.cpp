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
  std::vector<cv::Vec3d> camera_space(mesh.positions.size()), world_normals(mesh.normals.size());
  std::vector<cv::Point2d> pixels(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const cv::Vec3f& p = mesh.positions[v];
    const cv::Vec4d w = model_to_world * cv::Vec4d(p[0], p[1], p[2], 1);
    camera_space[v] = pose.to_camera({w[0], w[1], w[2]});
    if (camera_space[v][2] > kNearPlane) pixels[v] = pixel_of(camera, camera_space[v]);
  }
  for (size_t v = 0; v < mesh.normals.size(); ++v)
    world_normals[v] = cv::normalize(normal_matrix * cv::Vec3d(mesh.normals[v]));

  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const cv::Vec3i& tri = mesh.triangles[t];
    const double z[3] = {camera_space[tri[0]][2], camera_space[tri[1]][2], camera_space[tri[2]][2]};
    if (!(z[0] > kNearPlane && z[1] > kNearPlane && z[2] > kNearPlane)) continue;
    const cv::Point2d a = pixels[tri[0]], b = pixels[tri[1]], c = pixels[tri[2]];
    const double area = edge(a, b, c);
    if (std::fabs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(camera.width - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(camera.height - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
    const MeshMaterial& material = mesh.materials[size_t(mesh.triangle_material[t])];
    const bool textured = !material.texture.empty() && !mesh.uvs.empty();
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const cv::Point2d p(x + 0.5, y + 0.5);
        // Barycentric weights, positive inside for either winding (both faces are drawn).
        const double wa = edge(b, c, p) / area, wb = edge(c, a, p) / area,
                     wc = edge(a, b, p) / area;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        // Perspective-correct: interpolate 1/z and attributes / z.
        const double inv_z = wa / z[0] + wb / z[1] + wc / z[2], depth = 1 / inv_z;
        float& nearest = target.depth.at<float>(y, x);
        if (!(depth < nearest)) continue;
        const double pa = wa / z[0] * depth, pb = wb / z[1] * depth, pc = wc / z[2] * depth;
        const cv::Vec3d n = cv::normalize(pa * world_normals[tri[0]] + pb * world_normals[tri[1]] +
                                          pc * world_normals[tri[2]]);
        const double shade = light.ambient + light.sun * std::max(0.0, n.dot(sun));
        cv::Vec3f rgb = material.diffuse;
        if (textured)
          rgb =
              texel(material.texture, float(pa) * mesh.uvs[tri[0]] + float(pb) * mesh.uvs[tri[1]] +
                                          float(pc) * mesh.uvs[tri[2]]);
        nearest = float(depth);
        target.ids.at<int>(y, x) = id;
        target.colour.at<cv::Vec3b>(y, x) = {cv::saturate_cast<uchar>(255 * rgb[2] * shade),
                                             cv::saturate_cast<uchar>(255 * rgb[1] * shade),
                                             cv::saturate_cast<uchar>(255 * rgb[0] * shade)};
      }
  }
}

}  // namespace xyolo::dataset
