#include "xyolo/dataset/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace xyolo::dataset {

double CameraProfile::focal_px() const {
  return width / 2.0 / std::tan(horizontal_fov_deg * CV_PI / 360.0);
}

CameraProfile CameraProfile::scaled(int factor) const {
  CameraProfile c = *this;
  c.width *= factor, c.height *= factor;  // the centre and the focal length scale with the size
  return c;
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

// The undistorted radius r of a distorted one: r (1 + k1 r^2 + k2 r^4) = distorted, by bisection
// up to where the lens polynomial stops growing (beyond, a fisheye's polynomial folds back).
double undistorted_radius(const CameraProfile& camera, double distorted) {
  const auto lens = [&](double r) {
    return r * (1 + camera.k1 * r * r + camera.k2 * r * r * r * r);
  };
  double low = 0, high = std::max(distorted, 1e-9);
  for (int k = 0; k < 60 && lens(high) < distorted && lens(high * 1.5) > lens(high); ++k)
    high *= 1.5;
  for (int k = 0; k < 60; ++k) {
    const double mid = (low + high) / 2;
    (lens(mid) < distorted ? low : high) = mid;
  }
  return high;
}

double edge(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// Texture coordinates repeat; v grows upwards (row 0 is v = 1).
cv::Vec3f nearest_texel(const cv::Mat& texture, cv::Vec2f uv) {
  const float u = uv[0] - std::floor(uv[0]), v = uv[1] - std::floor(uv[1]);
  const int x = std::clamp(int(u * texture.cols), 0, texture.cols - 1);
  const int y = std::clamp(int((1 - v) * texture.rows), 0, texture.rows - 1);
  const cv::Vec3b bgr = texture.at<cv::Vec3b>(y, x);
  return {bgr[2] / 255.f, bgr[1] / 255.f, bgr[0] / 255.f};
}

cv::Vec3f bilinear_texel(const cv::Mat& level, float u, float v) {
  // cvFloor: this build targets plain x86-64, where std::floor is a library call.
  const float fx = (u - float(cvFloor(u))) * float(level.cols) - 0.5f;
  const float fy = (1 - (v - float(cvFloor(v)))) * float(level.rows) - 0.5f;
  int x0 = cvFloor(fx), y0 = cvFloor(fy);
  const float tx = fx - float(x0), ty = fy - float(y0);
  // Wrapped, as the coordinates repeat: x0 is in [-1, cols - 1] here.
  int x1 = x0 + 1, y1 = y0 + 1;
  if (x0 < 0) x0 += level.cols;
  if (x1 >= level.cols) x1 -= level.cols;
  if (y0 < 0) y0 += level.rows;
  if (y1 >= level.rows) y1 -= level.rows;
  const cv::Vec3f* top = level.ptr<cv::Vec3f>(y0);
  const cv::Vec3f* bottom = level.ptr<cv::Vec3f>(y1);
  const cv::Vec3f upper = top[x0] + (top[x1] - top[x0]) * tx;
  const cv::Vec3f lower = bottom[x0] + (bottom[x1] - bottom[x0]) * tx;
  return upper + (lower - upper) * ty;
}

// The mip level for a pixel's footprint (level-0 texels per pixel, squared), fractional: the
// sample blends the two levels around it (trilinear). Sampling one level only was no faster
// (14.8 against 14.7 ms per scene, bench_dataset's BM_MeshScene640x480/1).
float mip_lod(const std::vector<cv::Mat>& mipmaps, float footprint_squared) {
  const float lod = 0.5f * std::log2(std::max(footprint_squared, 1e-12f));
  return std::clamp(lod, 0.f, float(mipmaps.size() - 1));
}

// Every pixel whose centre lies inside the triangle (either winding), with its barycentric
// weights: fragment(x, y, w) where w are the screen-space weights of a, b and c.
template <typename Fragment>
void scan_triangle(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c, int width,
                   int height, Fragment&& fragment) {
  const double area = edge(a, b, c);
  if (!(std::fabs(area) >= 1e-12)) return;
  const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
  const int x1 = std::min(width - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
  const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
  const int y1 = std::min(height - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
  // The weights are affine: stepped along each row instead of recomputed. Each row visits only
  // the span between the edges it crosses: a triangle cut at the near plane can reach far
  // outside the image, and its box alone would be the whole screen.
  const cv::Vec3d step_x((b.y - c.y) / area, (c.y - a.y) / area, (a.y - b.y) / area);
  const cv::Point2d corners[3] = {a, b, c};
  for (int y = y0; y <= y1; ++y) {
    const double centre = y + 0.5;
    double left = x1 + 1, right = x0 - 1;
    for (int e = 0; e < 3; ++e) {
      const cv::Point2d &p = corners[e], &q = corners[(e + 1) % 3];
      if ((p.y - centre) * (q.y - centre) > 0 || p.y == q.y) continue;
      const double x = p.x + (centre - p.y) * (q.x - p.x) / (q.y - p.y);
      left = std::min(left, x), right = std::max(right, x);
    }
    const int from = std::max(x0, int(std::floor(left - 0.5)));
    const int to = std::min(x1, int(std::ceil(right - 0.5)));
    const cv::Point2d p(from + 0.5, centre);
    cv::Vec3d w(edge(b, c, p) / area, edge(c, a, p) / area, edge(a, b, p) / area);
    for (int x = from; x <= to; ++x, w += step_x)
      if (w[0] >= 0 && w[1] >= 0 && w[2] >= 0) fragment(x, y, w);
  }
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

cv::Vec3d ray_through(const CameraProfile& camera, const cv::Point2d& pixel) {
  const double f = camera.focal_px();
  const double u = (pixel.x - camera.width / 2.0) / f, v = (pixel.y - camera.height / 2.0) / f;
  const double distorted = std::hypot(u, v);
  const double scale = distorted > 0 ? undistorted_radius(camera, distorted) / distorted : 1;
  return cv::normalize(cv::Vec3d(u * scale, v * scale, 1));
}

RenderTarget make_target(const CameraProfile& camera, const cv::Scalar& background_bgr) {
  if (camera.width < 1 || camera.height < 1) throw std::invalid_argument("camera size below 1");
  RenderTarget t;
  t.colour = cv::Mat(camera.height, camera.width, CV_8UC3, background_bgr);
  t.depth = cv::Mat(camera.height, camera.width, CV_32F,
                    cv::Scalar(std::numeric_limits<float>::infinity()));
  t.ids = cv::Mat(camera.height, camera.width, CV_32S, cv::Scalar(-1));
  t.shadowed = cv::Mat::zeros(camera.height, camera.width, CV_8U);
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

// The camera's view as planes in camera space (inside: n . (x, y, z) + d >= 0): the near plane,
// and four sides a little wider than the image's corners. Clipping to the sides keeps every
// corner the lens projects near the image: a corner far outside maps (through the distortion
// polynomial) to where straight edges no longer follow the lens, and the ground under a fisheye
// camera opened gaps at the image's bottom.
struct ViewVolume {
  cv::Vec4d planes[5];
  explicit ViewVolume(const CameraProfile& camera);
  bool contains(const cv::Vec3d& p) const {
    for (const cv::Vec4d& q : planes)
      if (q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] < 0) return false;
    return true;
  }
};

ViewVolume::ViewVolume(const CameraProfile& camera) {
  const double corner = std::hypot(camera.width / 2.0, camera.height / 2.0) / camera.focal_px();
  const double high = undistorted_radius(camera, corner);
  const double t = 1.25 * high;  // |x / z| and |y / z| within t
  planes[0] = {0, 0, 1, -kNearPlane};
  planes[1] = {-1, 0, t, 0};
  planes[2] = {1, 0, t, 0};
  planes[3] = {0, -1, t, 0};
  planes[4] = {0, 1, t, 0};
}

// The part of a triangle inside the view volume (Sutherland-Hodgman, plane by plane): a convex
// polygon of 0 or 3 to 8 corners. Cut in camera space, before projection, so the attributes
// interpolate linearly.
std::vector<Corner> inside(const Corner (&t)[3], const ViewVolume& view) {
  std::vector<Corner> polygon(t, t + 3), kept;
  for (const cv::Vec4d& q : view.planes) {
    kept.clear();
    const auto side = [&](const Corner& c) {
      return q[0] * c.camera[0] + q[1] * c.camera[1] + q[2] * c.camera[2] + q[3];
    };
    for (size_t i = 0; i < polygon.size(); ++i) {
      const Corner &a = polygon[i], &b = polygon[(i + 1) % polygon.size()];
      const double sa = side(a), sb = side(b);
      if (sa >= 0) kept.push_back(a);
      if ((sa >= 0) != (sb >= 0)) kept.push_back(between(a, b, sa / (sa - sb)));
    }
    polygon.swap(kept);
    if (polygon.empty()) break;
  }
  return polygon;
}

// Calls draw(a, b, c) for the triangles that make up the part inside the view.
template <typename Draw>
void for_each_part_in_view(const Corner (&triangle)[3], const ViewVolume& view, Draw&& draw) {
  if (view.contains(triangle[0].camera) && view.contains(triangle[1].camera) &&
      view.contains(triangle[2].camera))
    return draw(triangle[0], triangle[1], triangle[2]);
  const std::vector<Corner> kept = inside(triangle, view);  // a fan
  for (size_t k = 2; k < kept.size(); ++k) draw(kept[0], kept[k - 1], kept[k]);
}

struct Surface {
  const MeshMaterial& material;
  bool textured;
  int id;
  const cv::Vec3d& sun;
  const Light& light;
  bool silhouette_only;  // depth and id, no colour
};

// One triangle whose corners are all in front of the camera, into the target.
void rasterize(const Corner& ca, const Corner& cb, const Corner& cc, const Surface& s,
               const CameraProfile& camera, RenderTarget& target) {
  const cv::Point2d a = pixel_of(camera, ca.camera), b = pixel_of(camera, cb.camera),
                    c = pixel_of(camera, cc.camera);
  const cv::Vec3d inverse_z(1 / ca.camera[2], 1 / cb.camera[2], 1 / cc.camera[2]);
  const double area = edge(a, b, c);
  // Perspective-correct: 1/z and attributes / z interpolate linearly on the screen, so each
  // corner's weight over z is affine in (x, y); these are its steps along x and y.
  const cv::Vec3d step_x =
      cv::Vec3d((b.y - c.y) / area, (c.y - a.y) / area, (a.y - b.y) / area).mul(inverse_z);
  const cv::Vec3d step_y =
      cv::Vec3d((c.x - b.x) / area, (a.x - c.x) / area, (b.x - a.x) / area).mul(inverse_z);
  // The UV at perspective-correct weights p (which sum to 1), and at weights over z; in float,
  // which took a third less time than double here.
  const cv::Vec3f us(ca.uv[0], cb.uv[0], cc.uv[0]), vs(ca.uv[1], cb.uv[1], cc.uv[1]);
  const auto uv_at = [&](const cv::Vec3f& p) { return cv::Vec2f(p.dot(us), p.dot(vs)); };
  const auto uv_of = [&](const cv::Vec3d& over_z) {
    return uv_at(cv::Vec3f(over_z / (over_z[0] + over_z[1] + over_z[2])));
  };
  const bool filtered = s.textured && !s.material.mipmaps.empty();
  const float texels_u = filtered ? float(s.material.mipmaps[0].cols) : 0;
  const float texels_v = filtered ? float(s.material.mipmaps[0].rows) : 0;
  // A flat face (one normal at its corners) has one shade.
  const bool flat = ca.normal == cb.normal && cb.normal == cc.normal;
  const float flat_shade =
      float(s.light.ambient + s.light.sun * std::max(0.0, ca.normal.dot(s.sun)));
  float lod = 0;  // the mip level for the pixel's footprint, fractional
  int footprint_x = 0, footprint_y = -1;
  float* depth_buffer = target.depth.ptr<float>();
  int* id_buffer = target.ids.ptr<int>();
  uchar* colour_buffer = target.colour.ptr<uchar>();
  const size_t row_pixels = size_t(target.depth.cols);  // the buffers are continuous
  scan_triangle(a, b, c, camera.width, camera.height, [&](int x, int y, const cv::Vec3d& w) {
    const cv::Vec3d over_z = w.mul(inverse_z);
    const double depth = 1 / (over_z[0] + over_z[1] + over_z[2]);
    const size_t at = size_t(y) * row_pixels + size_t(x);
    if (!(depth < depth_buffer[at])) return;
    if (s.silhouette_only) {
      depth_buffer[at] = float(depth), id_buffer[at] = s.id;
      return;
    }
    const cv::Vec3f p(over_z * depth);
    float shade = flat_shade;
    if (!flat) {
      const cv::Vec3d n = cv::normalize(p[0] * ca.normal + p[1] * cb.normal + p[2] * cc.normal);
      shade = float(s.light.ambient + s.light.sun * std::max(0.0, n.dot(s.sun)));
    }
    cv::Vec3f rgb = s.material.diffuse;
    if (filtered) {
      const cv::Vec2f uv = uv_at(p);
      if (y != footprint_y || x >= footprint_x + 4) {  // it changes slowly: every 4 pixels
        const cv::Vec2f du = (uv_of(over_z + step_x) - uv).mul({texels_u, texels_v});
        const cv::Vec2f dv = (uv_of(over_z + step_y) - uv).mul({texels_u, texels_v});
        lod = mip_lod(s.material.mipmaps, std::max(du.dot(du), dv.dot(dv)));
        footprint_x = x, footprint_y = y;
      }
      const size_t fine = size_t(lod);
      const float t = lod - float(fine);
      rgb = bilinear_texel(s.material.mipmaps[fine], uv[0], uv[1]);
      if (t > 0 && fine + 1 < s.material.mipmaps.size())
        rgb += (bilinear_texel(s.material.mipmaps[fine + 1], uv[0], uv[1]) - rgb) * t;
    } else if (s.textured) {
      rgb = nearest_texel(s.material.texture, uv_at(p));
    }
    depth_buffer[at] = float(depth);
    id_buffer[at] = s.id;
    uchar* bgr = colour_buffer + 3 * at;
    const float scale = 255 * shade;
    bgr[0] = cv::saturate_cast<uchar>(rgb[2] * scale);
    bgr[1] = cv::saturate_cast<uchar>(rgb[1] * scale);
    bgr[2] = cv::saturate_cast<uchar>(rgb[0] * scale);
  });
}

}  // namespace

namespace {

void draw(const Mesh& mesh, const cv::Matx44d& model_to_world, int id, const CameraProfile& camera,
          const CameraPose& pose, const Light& light, RenderTarget& target, bool silhouette_only) {
  if (!target.depth.isContinuous() || !target.ids.isContinuous() || !target.colour.isContinuous() ||
      target.depth.size() != cv::Size(camera.width, camera.height))
    throw std::invalid_argument("draw_mesh: the target is not make_target's for this camera");
  const cv::Vec3d sun = cv::normalize(light.towards_sun);
  const cv::Matx33d normal_matrix = linear_part(model_to_world).inv().t();
  const ViewVolume view(camera);
  std::vector<Corner> corners(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    corners[v].camera = pose.to_camera(transform_point(model_to_world, mesh.positions[v]));
    if (v < mesh.normals.size())
      corners[v].normal = cv::normalize(normal_matrix * cv::Vec3d(mesh.normals[v]));
    if (v < mesh.uvs.size()) corners[v].uv = mesh.uvs[v];
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const cv::Vec3i& tri = mesh.triangles[t];
    const MeshMaterial& material = mesh.materials[size_t(mesh.triangle_material[t])];
    const Surface surface{
        material, !material.texture.empty() && !mesh.uvs.empty(), id, sun, light, silhouette_only};
    const Corner triangle[3] = {corners[size_t(tri[0])], corners[size_t(tri[1])],
                                corners[size_t(tri[2])]};
    for_each_part_in_view(triangle, view, [&](const Corner& a, const Corner& b, const Corner& c) {
      rasterize(a, b, c, surface, camera, target);
    });
  }
}

}  // namespace

void draw_mesh(const Mesh& mesh, const cv::Matx44d& model_to_world, int id,
               const CameraProfile& camera, const CameraPose& pose, const Light& light,
               RenderTarget& target) {
  draw(mesh, model_to_world, id, camera, pose, light, target, false);
}

void draw_silhouette(const Mesh& mesh, const cv::Matx44d& model_to_world, int id,
                     const CameraProfile& camera, const CameraPose& pose, RenderTarget& target) {
  draw(mesh, model_to_world, id, camera, pose, Light{}, target, true);
}

void smooth_object_edges(RenderTarget& target) {
  const cv::Mat& ids = target.ids;
  cv::Mat outline = cv::Mat::zeros(ids.size(), CV_8U);
  const cv::Rect inner(0, 0, ids.cols - 1, ids.rows - 1);
  outline(inner) |= ids(inner) != ids(inner + cv::Point(1, 0));
  outline(inner) |= ids(inner) != ids(inner + cv::Point(0, 1));
  cv::dilate(outline, outline, cv::Mat());  // both sides of the outline
  cv::Mat mean;
  cv::blur(target.colour, mean, {3, 3});
  mean.copyTo(target.colour, outline);
}

void draw_shadow(const Mesh& mesh, const cv::Matx44d& model_to_world, double ground_z,
                 int ground_id, const CameraProfile& camera, const CameraPose& pose,
                 const Light& light, RenderTarget& target) {
  const cv::Vec3d sun = cv::normalize(light.towards_sun);
  if (!(sun[2] > 1e-3)) return;
  const ViewVolume view(camera);
  // In the shadow only the ambient share of the ground's light is left.
  const double lit = light.ambient + light.sun * sun[2];
  const double keep = lit > 0 ? light.ambient / lit : 1;
  std::vector<Corner> corners(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const cv::Vec3d p = transform_point(model_to_world, mesh.positions[v]);
    const double above = std::max(0.0, p[2] - ground_z);
    corners[v].camera = pose.to_camera(p - (above / sun[2]) * sun);  // along the sun's rays
  }
  // The shadow lies on the ground plane, and a camera ray meets that plane once: a pixel that
  // shows the ground shows the shadow's point, so no depth test is needed.
  for (const cv::Vec3i& tri : mesh.triangles) {
    const Corner triangle[3] = {corners[size_t(tri[0])], corners[size_t(tri[1])],
                                corners[size_t(tri[2])]};
    for_each_part_in_view(triangle, view, [&](const Corner& a, const Corner& b, const Corner& c) {
      scan_triangle(pixel_of(camera, a.camera), pixel_of(camera, b.camera),
                    pixel_of(camera, c.camera), camera.width, camera.height,
                    [&](int x, int y, const cv::Vec3d&) {
                      uchar& done = target.shadowed.at<uchar>(y, x);
                      if (done || target.ids.at<int>(y, x) != ground_id) return;
                      done = 255;
                      cv::Vec3b& bgr = target.colour.at<cv::Vec3b>(y, x);
                      for (int k = 0; k < 3; ++k) bgr[k] = cv::saturate_cast<uchar>(bgr[k] * keep);
                    });
    });
  }
}

}  // namespace xyolo::dataset
