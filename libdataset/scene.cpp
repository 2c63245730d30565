#include "xyolo/dataset/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "scene_parts.h"
#include "text_util.h"
#include "xyolo/dataset/augment.h"
#include "xyolo/dataset/error.h"
#include "yaml_tree.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {

// ---------------------------------------------------------------------------------------------
// SCENE.yaml

namespace {

Range range_of(const nlohmann::json& value) {
  if (value.is_number()) return {value.get<double>(), value.get<double>()};
  return {value[0].get<double>(), value[1].get<double>()};
}

// Paths in the file are relative to its folder.
std::string beside(const std::string& file, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(file).parent_path() / path).lexically_normal().string();
}

void check_range(const Range& r, const char* name, double lowest, double highest) {
  if (!(r.min >= lowest && r.min <= r.max && r.max <= highest))
    throw std::invalid_argument(std::string(name) + ": [min, max] with min <= max, within [" +
                                std::to_string(lowest) + ", " + std::to_string(highest) + "]");
}

void validate(const SceneConfig& c) {
  if (c.camera.width < 32 || c.camera.height < 32 || !(c.camera.horizontal_fov_deg > 1) ||
      !(c.camera.horizontal_fov_deg < 179))
    throw std::invalid_argument("camera: at least 32x32 pixels and a field of view in (1, 179)");
  check_range(c.camera_height, "camera.height_m", 0.05, 10);
  check_range(c.camera_tilt, "camera.tilt_deg", -30, 90);
  check_range(c.ball_count, "ball.count", 0, 50);
  check_range(c.ball_distance, "ball.distance", 0.05, 100);
  check_range(c.robot_count, "robots.count", 0, 50);
  check_range(c.sun_elevation, "sun.elevation_deg", 0, 90);
  check_range(c.motion_blur_px, "image.motion_blur_px", 1, 200);
  if (!(c.ball_diameter > 0) || !(c.robot_height > 0) || !(c.goal_width > 0) ||
      !(c.goal_height > 0) || !(c.post_diameter > 0))
    throw std::invalid_argument("ball, robot and goal sizes must be positive");
  if (c.supersampling < 1 || c.supersampling > 4)
    throw std::invalid_argument("image.supersampling: 1 to 4");
}

}  // namespace

SceneConfig parse_scene_config(const std::string& text, const std::string& file) {
  const nlohmann::json j = parse_yaml_config(
      text, file, "scene.schema.json", "a scene is a map of sections (camera, ball, robots, ...)");
  SceneConfig c;
  const auto section = [&](const char* name) -> const nlohmann::json& {
    static const nlohmann::json empty = nlohmann::json::object();
    return j.contains(name) ? j[name] : empty;
  };
  const auto get = [](const nlohmann::json& s, const char* key, auto& value) {
    if (s.contains(key)) value = s[key].get<std::decay_t<decltype(value)>>();
  };
  const auto get_range = [](const nlohmann::json& s, const char* key, Range& value) {
    if (s.contains(key)) value = range_of(s[key]);
  };
  get(j, "type", c.type);
  const nlohmann::json& camera = section("camera");
  if (camera.contains("calibration"))
    c.camera = read_camera_calibration(beside(file, camera["calibration"]));
  get(camera, "width", c.camera.width);
  get(camera, "height", c.camera.height);
  get(camera, "horizontal_fov_deg", c.camera.horizontal_fov_deg);
  get(camera, "k1", c.camera.k1);
  get(camera, "k2", c.camera.k2);
  get_range(camera, "height_m", c.camera_height);
  get_range(camera, "tilt_deg", c.camera_tilt);
  get(camera, "look_at_goal", c.look_at_goal);
  const nlohmann::json& ball = section("ball");
  if (ball.contains("mesh")) c.ball_mesh = beside(file, ball["mesh"]);
  get(ball, "diameter", c.ball_diameter);
  get_range(ball, "count", c.ball_count);
  get_range(ball, "distance", c.ball_distance);
  get(ball, "in_view", c.ball_in_view);
  const nlohmann::json& robots = section("robots");
  if (robots.contains("mesh")) c.robot_mesh = beside(file, robots["mesh"]);
  get(robots, "height", c.robot_height);
  get_range(robots, "count", c.robot_count);
  const nlohmann::json& goal = section("goal");
  get(goal, "width", c.goal_width);
  get(goal, "height", c.goal_height);
  get(goal, "post_diameter", c.post_diameter);
  const nlohmann::json& field = section("field");
  get(field, "length", c.field.length);
  get(field, "width", c.field.width);
  get(field, "border", c.field.border);
  get(field, "line_width", c.field.line_width);
  get_range(section("sun"), "elevation_deg", c.sun_elevation);
  const nlohmann::json& image = section("image");
  get(image, "motion_blur", c.motion_blur);
  get_range(image, "motion_blur_px", c.motion_blur_px);
  get(image, "noise", c.noise);
  get(image, "supersampling", c.supersampling);
  if (image.contains("backgrounds")) c.backgrounds = beside(file, image["backgrounds"]);
  try {
    validate(c);
  } catch (const std::invalid_argument& e) {
    throw InputError({file, 1}, e.what());
  }
  return c;
}

SceneConfig read_scene_config(const std::string& path) {
  return parse_scene_config(read_text_file(path), path);
}

CameraProfile read_camera_calibration(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError({path, 0}, std::string("not an OpenCV calibration file: ") + e.err);
  }
  if (!fs.isOpened()) throw InputError({path, 0}, "cannot open the calibration file");
  cv::Mat matrix, distortion;
  int width = 0, height = 0;
  fs["camera_matrix"] >> matrix;
  fs["distortion_coefficients"] >> distortion;
  fs["image_width"] >> width;
  fs["image_height"] >> height;
  if (matrix.rows != 3 || matrix.cols != 3 || width < 1 || height < 1)
    throw InputError({path, 0},
                     "needs camera_matrix (3x3), image_width and image_height, as OpenCV's "
                     "calibration writes them");
  matrix.convertTo(matrix, CV_64F);
  CameraProfile c;
  c.width = width, c.height = height;
  c.horizontal_fov_deg = 2 * std::atan(width / 2.0 / matrix.at<double>(0, 0)) * 180 / CV_PI;
  if (distortion.total() >= 2) {
    distortion.convertTo(distortion, CV_64F);
    c.k1 = distortion.at<double>(0), c.k2 = distortion.at<double>(1);
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// Placing and drawing

namespace scene_parts {

double uniform(std::mt19937_64& rng, double a, double b) {
  return a + (b - a) * std::uniform_real_distribution<double>(0, 1)(rng);
}
double uniform(std::mt19937_64& rng, const Range& r) {
  return uniform(rng, r.min, r.max);
}
int count_in(std::mt19937_64& rng, const Range& r) {
  return int(std::floor(uniform(rng, r.min, r.max + 1 - 1e-9)));
}
double radians(double degrees) {
  return degrees * CV_PI / 180;
}

cv::Matx44d translation(const cv::Vec3d& t) {
  return cv::Matx44d(1, 0, 0, t[0], 0, 1, 0, t[1], 0, 0, 1, t[2], 0, 0, 0, 1);
}

cv::Matx44d rotation(const cv::Vec3d& axis_angle) {
  const double angle = cv::norm(axis_angle);
  const cv::Vec3d k = angle > 0 ? axis_angle / angle : cv::Vec3d(0, 0, 1);
  const cv::Matx33d K(0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0);
  const cv::Matx33d r = cv::Matx33d::eye() + std::sin(angle) * K + (1 - std::cos(angle)) * K * K;
  return cv::Matx44d(r(0, 0), r(0, 1), r(0, 2), 0, r(1, 0), r(1, 1), r(1, 2), 0, r(2, 0), r(2, 1),
                     r(2, 2), 0, 0, 0, 0, 1);
}

cv::Matx44d random_turn(std::mt19937_64& rng) {
  const cv::Vec3d spin(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  return rotation(spin * (CV_PI / std::max(1e-9, cv::norm(spin))));
}

cv::Rect screen_bounds(const Mesh& mesh, const cv::Matx44d& to_world, const CameraProfile& camera,
                       const CameraPose& pose) {
  const cv::Rect image(0, 0, camera.width, camera.height);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const cv::Vec3f& p : mesh.positions) {
    cv::Point2d pixel;
    if (!project(camera, pose, transform_point(to_world, p), pixel)) return image;
    x0 = std::min(x0, pixel.x), y0 = std::min(y0, pixel.y);
    x1 = std::max(x1, pixel.x), y1 = std::max(y1, pixel.y);
  }
  if (!(x1 >= x0)) return {};
  const cv::Rect box(
      cv::Point(int(std::floor(std::max(-1.0, x0))), int(std::floor(std::max(-1.0, y0)))),
      cv::Point(int(std::ceil(std::min(1e6, x1))) + 1, int(std::ceil(std::min(1e6, y1))) + 1));
  return box & image;
}

Mesh fitted(const std::string& path, const cv::Matx44d& turn, double size, bool by_height) {
  Mesh mesh = load_mesh(path);
  try {
    fit_to_size(mesh, turn, size, by_height);
  } catch (const std::invalid_argument& e) {
    throw InputError({path, 0}, e.what());
  }
  return mesh;
}

}  // namespace scene_parts

using namespace scene_parts;

namespace {

// Object ids in the id buffer (kFirstLabelled and up: the labelled objects).
constexpr int kField = 0, kGoalFrame = 1;

struct Placed {
  const Mesh* mesh;
  cv::Matx44d to_world;
  std::string type;  // "" for the goal frame, which is not labelled
  cv::Vec3d foot;    // a post's foot, on the ground
};

// A wall, boards and people beyond the field: a photograph when the config has some.
void paint_background(cv::Mat& colour, const std::vector<std::string>& photos,
                      std::mt19937_64& rng) {
  if (!photos.empty()) {
    const cv::Mat photo = cv::imread(photos[rng() % photos.size()], cv::IMREAD_COLOR);
    if (!photo.empty()) {
      cv::resize(photo, colour, colour.size(), 0, 0, cv::INTER_AREA);
      return;
    }
  }
  const cv::Vec3d top(uniform(rng, 60, 230), uniform(rng, 60, 230), uniform(rng, 60, 230));
  const cv::Vec3d bottom = top * uniform(rng, 0.5, 0.9);
  for (int y = 0; y < colour.rows; ++y) {
    const double t = double(y) / colour.rows;
    colour.row(y).setTo(cv::Scalar(top * (1 - t) + bottom * t));
  }
  const int blocks = int(uniform(rng, 3, 14));
  for (int k = 0; k < blocks; ++k) {
    const int w = int(uniform(rng, 0.02, 0.25) * colour.cols);
    const int h = int(uniform(rng, 0.05, 0.6) * colour.rows);
    const cv::Point at(int(uniform(rng, -0.1, 1) * colour.cols),
                       int(uniform(rng, 0.1, 0.7) * colour.rows));
    cv::rectangle(colour, cv::Rect(at, cv::Size(w, h)),
                  cv::Scalar(uniform(rng, 0, 255), uniform(rng, 0, 255), uniform(rng, 0, 255)),
                  cv::FILLED);
  }
}

Point clamped(const cv::Point2d& p, const CameraProfile& camera) {
  return {std::clamp(p.x, 0.0, double(camera.width)), std::clamp(p.y, 0.0, double(camera.height))};
}

}  // namespace

MeshSceneRenderer::MeshSceneRenderer(SceneConfig config) : config_(std::move(config)) {
  validate(config_);
  ball_ = config_.ball_mesh.empty()
              ? make_football(config_.ball_diameter)
              : fitted(config_.ball_mesh, cv::Matx44d::eye(), config_.ball_diameter, false);
  robot_ = config_.robot_mesh.empty()  // a robot's file has y up, as glTF and most formats do
               ? make_robot(config_.robot_height)
               : fitted(config_.robot_mesh, y_up_to_z_up(), config_.robot_height, true);
  const MeshMaterial paint{"goal", {0.95f, 0.95f, 0.95f}, {}, {}};
  post_ = make_cylinder(config_.post_diameter / 2, config_.goal_height, 16, paint);
  crossbar_ = make_cylinder(config_.post_diameter / 2,
                            config_.goal_width + 2 * config_.post_diameter, 12, paint);
  noise_.create(config_.camera.height + 64, config_.camera.width + 64, CV_32FC3);
  cv::RNG(1).fill(noise_, cv::RNG::NORMAL, 0, 1);
  const cv::Vec3f grasses[] = {
      {0.18f, 0.45f, 0.16f}, {0.25f, 0.52f, 0.2f}, {0.14f, 0.38f, 0.2f}, {0.3f, 0.5f, 0.25f}};
  for (size_t k = 0; k < std::size(grasses); ++k)
    fields_.push_back(make_field(config_.field, grasses[k], 0.04 + 0.03 * double(k), k + 1));
  if (!config_.backgrounds.empty()) {
    if (!fs::is_directory(config_.backgrounds))
      throw InputError({config_.backgrounds, 0}, "backgrounds: not a folder");
    for (const auto& entry : fs::directory_iterator(config_.backgrounds)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (ext == ".jpg" || ext == ".jpeg" || ext == ".png") backgrounds_.push_back(entry.path());
    }
    std::sort(backgrounds_.begin(), backgrounds_.end());
    if (backgrounds_.empty())
      throw InputError({config_.backgrounds, 0}, "backgrounds: no .jpg or .png images");
  }
}

Scene MeshSceneRenderer::render(std::mt19937_64& rng) const {
  return render(rng, nullptr);
}

Scene MeshSceneRenderer::render(std::mt19937_64& rng, SceneTruth* truth) const {
  const SceneConfig& c = config_;
  const int ss = c.supersampling;
  const CameraProfile& camera = c.camera;
  const CameraProfile big = camera.scaled(ss);
  const double hl = c.field.length / 2, hw = c.field.width / 2;

  // The camera: a humanoid's head somewhere on the field, often facing a goal.
  const cv::Vec3d eye(uniform(rng, -hl, hl), uniform(rng, -hw, hw), uniform(rng, c.camera_height));
  double yaw = uniform(rng, -CV_PI, CV_PI);
  if (uniform(rng, 0, 1) < c.look_at_goal) {
    const double goal_x = rng() % 2 ? hl : -hl;
    yaw = std::atan2(-eye[1], goal_x - eye[0]) + radians(uniform(rng, -25, 25));
  }
  const double tilt = radians(uniform(rng, c.camera_tilt));
  const cv::Vec3d forward(std::cos(yaw) * std::cos(tilt), std::sin(yaw) * std::cos(tilt),
                          -std::sin(tilt));
  const CameraPose pose = CameraPose::look_at(eye, eye + forward, {0, 0, -1});
  if (truth) *truth = {pose, {}};
  const double elevation = radians(uniform(rng, c.sun_elevation)),
               azimuth = uniform(rng, 0, 2 * CV_PI);
  Light light;
  light.towards_sun = {std::cos(elevation) * std::cos(azimuth),
                       std::cos(elevation) * std::sin(azimuth), std::sin(elevation)};
  light.ambient = uniform(rng, 0.3, 0.55);
  light.sun = (1 - light.ambient) * uniform(rng, 0.85, 1.15);

  // The objects.
  std::vector<Placed> objects;
  const double r = c.post_diameter / 2;
  for (const double side : {-1.0, 1.0}) {
    for (const double post_y : {-1.0, 1.0}) {
      const cv::Vec3d foot(side * (hl + r), post_y * (c.goal_width / 2 + r), 0);
      objects.push_back({&post_, translation(foot), "goalpost", foot});
    }
    // The crossbar along y, its top at the posts' top.
    const cv::Matx44d along_y = rotation({-CV_PI / 2, 0, 0});
    objects.push_back(
        {&crossbar_,
         translation({side * (hl + r), -(c.goal_width / 2 + 2 * r), c.goal_height - r}) * along_y,
         "",
         {}});
  }
  // A ground point: in view, where the ray through a random pixel (taken back through the lens)
  // meets the ground between `near` and `far` metres away, or anywhere on the field.
  const auto somewhere = [&](double near, double far, double in_view) {
    if (uniform(rng, 0, 1) < in_view)
      for (int attempt = 0; attempt < 20; ++attempt) {
        const double x = uniform(rng, 0, camera.width), y = uniform(rng, 0, camera.height);
        const cv::Vec3d ray = pose.world_to_camera.t() * ray_through(camera, {x, y});
        if (!(ray[2] < -1e-6)) continue;  // at or above the horizon
        const cv::Vec3d ground = eye + (-eye[2] / ray[2]) * ray;
        const double d = cv::norm(ground - eye);
        if (d >= near && d <= far) return cv::Vec3d(ground[0], ground[1], 0);
      }
    return cv::Vec3d(uniform(rng, -hl - c.field.border / 2, hl + c.field.border / 2),
                     uniform(rng, -hw - c.field.border / 2, hw + c.field.border / 2), 0);
  };
  std::vector<cv::Vec3d> taken;  // ground positions, so that objects do not stand in each other
  const auto free_at = [&](const cv::Vec3d& p, double clearance) {
    for (const Placed& o : objects)
      if (o.type == "goalpost" && cv::norm(p - o.foot) < clearance) return false;
    for (const cv::Vec3d& t : taken)
      if (cv::norm(p - t) < clearance) return false;
    return cv::norm(cv::Vec2d(p[0] - eye[0], p[1] - eye[1])) > clearance;
  };
  const int balls = count_in(rng, c.ball_count);
  for (int k = 0; k < balls; ++k)
    for (int attempt = 0; attempt < 20; ++attempt) {
      const cv::Vec3d at = somewhere(c.ball_distance.min, c.ball_distance.max, c.ball_in_view);
      if (!free_at(at, c.ball_diameter)) continue;
      taken.push_back(at);
      objects.push_back({&ball_,
                         translation(at + cv::Vec3d(0, 0, c.ball_diameter / 2)) * random_turn(rng),
                         "ball", at});
      break;
    }
  std::vector<Mesh> robots(size_t(count_in(rng, c.robot_count)), robot_);
  for (Mesh& robot : robots) {
    if (robot.materials.size() > 1)  // a team colour on the marker
      robot.materials[1].diffuse =
          rng() % 2 ? cv::Vec3f(0.8f, 0.15f, 0.1f) : cv::Vec3f(0.1f, 0.25f, 0.8f);
    for (int attempt = 0; attempt < 20; ++attempt) {
      const cv::Vec3d at = somewhere(0.6, 5, 0.6);
      if (!free_at(at, 0.35)) continue;
      taken.push_back(at);
      objects.push_back(
          {&robot, translation(at) * rotation({0, 0, uniform(rng, -CV_PI, CV_PI)}), "robot", at});
      break;
    }
  }

  // Draw: what lies beyond, the field, the shadows on it, then the objects.
  // Each thread keeps its buffers: allocating them for every scene cost a third of its time.
  thread_local RenderTarget target, alone;
  if (target.colour.size() != cv::Size(big.width, big.height)) {
    target = make_target(big, cv::Scalar(0, 0, 0));
    alone = make_target(big, cv::Scalar(0, 0, 0));
  } else {
    target.depth.setTo(std::numeric_limits<float>::infinity());
    target.ids.setTo(-1);
    target.shadowed.setTo(0);
  }
  paint_background(target.colour, backgrounds_, rng);
  draw_mesh(fields_[rng() % fields_.size()], cv::Matx44d::eye(), kField, big, pose, light, target);
  for (const Placed& o : objects)
    draw_shadow(*o.mesh, o.to_world, 0, kField, big, pose, light, target);
  for (size_t k = 0; k < objects.size(); ++k)
    draw_mesh(*objects[k].mesh, objects[k].to_world,
              objects[k].type.empty() ? kGoalFrame : kFirstLabelled + int(k), big, pose, light,
              target);

  Scene scene;
  if (ss > 1) {
    cv::resize(target.colour, scene.image, {camera.width, camera.height}, 0, 0, cv::INTER_AREA);
  } else {
    smooth_object_edges(target);
    scene.image = target.colour.clone();
  }
  double blur = 0;
  if (uniform(rng, 0, 1) < c.motion_blur) {
    blur = std::round(uniform(rng, c.motion_blur_px));  // the kernel's length in whole pixels
    // A head turns more often than it nods.
    const double angle =
        uniform(rng, 0, 1) < 0.7 ? radians(uniform(rng, -20, 20)) : uniform(rng, 0, CV_PI);
    line_motion_blur(scene.image, int(blur), angle);
  }
  // Exposure and sensor noise: a window of the renderer's fixed noise field at a random place
  // (drawing fresh normal noise took longer than the rest of the scene).
  const double gain = uniform(rng, 0.8, 1.2), sigma = uniform(rng, 0, c.noise * 255);
  const cv::Point origin(int(rng() % size_t(noise_.cols - camera.width + 1)),
                         int(rng() % size_t(noise_.rows - camera.height + 1)));
  cv::Mat pixels;
  scene.image.convertTo(pixels, CV_32FC3, gain);
  cv::scaleAdd(noise_(cv::Rect(origin, scene.image.size())), sigma, pixels, pixels);
  pixels.convertTo(scene.image, CV_8UC3);

  // Labels: each object drawn alone gives its box and its pixel count; the scene's id buffer,
  // how much of it is seen.
  // `alone` is left clean (no ids, infinite depth) after each object.
  for (size_t k = 0; k < objects.size(); ++k) {
    const Placed& o = objects[k];
    if (o.type.empty()) continue;
    const int id = kFirstLabelled + int(k);
    const cv::Rect bounds = screen_bounds(*o.mesh, o.to_world, big, pose);
    if (bounds.empty()) continue;
    draw_silhouette(*o.mesh, o.to_world, id, big, pose, alone);
    const cv::Mat mine = alone.ids(bounds) == id;
    ObjectLabel label;
    label.type = o.type;
    label.position = o.type == "ball" ? o.foot + cv::Vec3d(0, 0, c.ball_diameter / 2) : o.foot;
    label.alone_px = cv::countNonZero(mine);
    alone.ids(bounds).setTo(-1), alone.depth(bounds).setTo(std::numeric_limits<float>::infinity());
    if (label.alone_px == 0) continue;
    label.visible_px = cv::countNonZero(target.ids(bounds) == id);
    const cv::Rect pixels_box = cv::boundingRect(mine) + bounds.tl();
    label.box = cv::Rect2d(pixels_box.x / double(ss), pixels_box.y / double(ss),
                           pixels_box.width / double(ss), pixels_box.height / double(ss));
    if (o.type == "goalpost") {
      // The post's outline as seen: its two sides, a radius either way across the view.
      cv::Vec3d top = o.foot + cv::Vec3d(0, 0, c.goal_height);
      const cv::Vec3d across = cv::normalize(cv::Vec3d(0, 0, 1).cross(o.foot - eye)) * r;
      double foot_depth = 0, top_depth = 0;
      cv::Point2d p;
      project(camera, pose, o.foot, p, &foot_depth);
      project(camera, pose, top, p, &top_depth);
      if (foot_depth <= 2 * kNearPlane) continue;  // its foot is behind the camera
      if (top_depth <= 2 * kNearPlane)             // the part of the post in front of the camera
        top = o.foot + (top - o.foot) * ((foot_depth - 2 * kNearPlane) / (foot_depth - top_depth));
      for (const cv::Vec3d& corner :
           {o.foot - across, o.foot + across, top + across, top - across}) {
        project(camera, pose, corner, p);
        label.corners.push_back(clamped(p, camera));
      }
    }
    label.blurred = blur >= std::max(3.0, 0.1 * std::min(label.box.width, label.box.height));
    Annotation a;
    a.type = label.type;
    a.blurred = label.blurred;
    a.concealed = label.visible_px < 0.5 * label.alone_px;
    if (o.type == "goalpost") {
      a.vector = label.corners;
      for (size_t i = a.vector.size(); i > 1; --i) std::swap(a.vector[i - 1], a.vector[rng() % i]);
    } else {
      a.vector = {{label.box.x, label.box.y},
                  {label.box.x + label.box.width, label.box.y + label.box.height}};
    }
    scene.annotations.push_back(a);
    if (truth) truth->objects.push_back(label);
  }
  return scene;
}

}  // namespace xyolo::dataset
