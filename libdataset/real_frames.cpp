#include "xyolo/dataset/real_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "scene_parts.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/image_file.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {

using namespace scene_parts;

// ---------------------------------------------------------------------------------------------
// What both kinds of scene share

namespace {

// A ball's box that can be painted over: in the image, not concealed, at least 4 px, clear of the
// border (a cut box says nothing of the ball's size or centre). Unknown sizes (0) do not cut.
bool paintable_box(const Annotation& a, int width, int height, cv::Rect2d& box) {
  if (a.type != "ball" || !a.in_image || a.concealed || a.vector.size() < 2) return false;
  const double x1 = std::min(a.vector[0].x, a.vector[1].x),
               x2 = std::max(a.vector[0].x, a.vector[1].x);
  const double y1 = std::min(a.vector[0].y, a.vector[1].y),
               y2 = std::max(a.vector[0].y, a.vector[1].y);
  box = cv::Rect2d(x1, y1, x2 - x1, y2 - y1);
  const bool inside =
      x1 > 1 && y1 > 1 && (width <= 0 || x2 < width - 1) && (height <= 0 || y2 < height - 1);
  return box.width >= 4 && box.height >= 4 && inside;
}

// The old ball's motion blur: a blurred ball's box is the ball stretched along its motion, so its
// shorter side is the ball and the rest the smear (only along x or y: a diagonal smear stretches
// both sides and is not told from a larger ball). 0 where the box is round within 15%, or the
// smear under 2 px (a 1-px line blurs nothing).
int smear_length(const Annotation& a, const cv::Rect2d& box, bool& along_x) {
  along_x = box.width >= box.height;
  const double longer = std::max(box.width, box.height), shorter = std::min(box.width, box.height);
  const int length = int(std::lround(longer - shorter));
  return a.blurred && longer >= 1.15 * shorter && length >= 2 ? length : 0;
}

// The painted ball (ids == id in `tight`) smeared by a line of `length` pixels along one axis:
// its colour weighted by its coverage and the coverage itself are blurred, then laid over what
// was under it (the frame under the ball, the target elsewhere). The ball's ids are cleared, so
// that the edge smoothing leaves the smear alone. Returns the smear's box as the old label was
// drawn, around all of it: where the coverage is above 2% (at half, it would be the sharp ball's).
cv::Rect smear_ball(RenderTarget& target, const cv::Mat& frame, const cv::Rect& tight, int id,
                    bool along_x, int length) {
  const cv::Rect region =
      (along_x ? cv::Rect(tight.x - length, tight.y, tight.width + 2 * length, tight.height)
               : cv::Rect(tight.x, tight.y - length, tight.width, tight.height + 2 * length)) &
      cv::Rect(0, 0, frame.cols, frame.rows);
  const cv::Mat ball_mask = target.ids(region) == id;
  cv::Mat coverage, colour, under;
  ball_mask.convertTo(coverage, CV_32F, 1 / 255.0);
  target.colour(region).convertTo(colour, CV_32FC3);
  target.colour(region).copyTo(under);
  frame(region).copyTo(under, ball_mask);
  under.convertTo(under, CV_32FC3);
  cv::Mat coverage3;
  cv::merge(std::vector<cv::Mat>(3, coverage), coverage3);
  cv::Mat weighted = colour.mul(coverage3);
  const cv::Mat line =
      (along_x ? cv::Mat::ones(1, length, CV_32F) : cv::Mat::ones(length, 1, CV_32F)) /
      double(length);
  cv::filter2D(weighted, weighted, -1, line, {-1, -1}, 0, cv::BORDER_CONSTANT);
  cv::filter2D(coverage, coverage, -1, line, {-1, -1}, 0, cv::BORDER_CONSTANT);
  cv::merge(std::vector<cv::Mat>(3, coverage), coverage3);
  const cv::Mat smeared = weighted + under.mul(cv::Scalar::all(1) - coverage3);
  smeared.convertTo(target.colour(region), CV_8UC3);
  target.ids(region).setTo(-1, ball_mask);
  return cv::boundingRect(coverage > 0.02f) + region.tl();
}

// A sun somewhere above (`up` is the world's up), light as in the mesh scenes.
Light random_sun(std::mt19937_64& rng, const cv::Vec3d& up) {
  const double elevation = radians(uniform(rng, 25, 80)), azimuth = uniform(rng, 0, 2 * CV_PI);
  const cv::Vec3d across(1, 0, 0), ahead = up.cross(across);
  Light light;
  light.towards_sun =
      std::cos(elevation) * (std::cos(azimuth) * across + std::sin(azimuth) * ahead) +
      std::sin(elevation) * up;
  light.ambient = uniform(rng, 0.3, 0.55);
  light.sun = (1 - light.ambient) * uniform(rng, 0.85, 1.15);
  return light;
}

// The mean grey level of the ellipse in a ball's box: the ball as the frame shows it.
double ball_level(const cv::Mat& frame, const cv::Rect2d& box) {
  const cv::Rect around =
      cv::Rect(cv::Point(int(box.x) - 1, int(box.y) - 1),
               cv::Point(int(box.x + box.width) + 2, int(box.y + box.height) + 2)) &
      cv::Rect(0, 0, frame.cols, frame.rows);
  cv::Mat ellipse = cv::Mat::zeros(around.size(), CV_8U);
  const cv::Point2d centre(box.x + box.width / 2, box.y + box.height / 2);
  cv::ellipse(ellipse, cv::RotatedRect(centre - cv::Point2d(around.tl()), box.size(), 0), 255,
              cv::FILLED);
  const cv::Scalar mean = cv::mean(frame(around), ellipse);
  return (mean[0] + mean[1] + mean[2]) / 3;
}

// The drawn ball (`mine` in `bounds`) brought to a grey level, within 0.6-1.6x of its own.
void bring_to_level(RenderTarget& target, const cv::Rect& bounds, const cv::Mat& mine,
                    double level) {
  const cv::Scalar mean = cv::mean(target.colour(bounds), mine);
  const double own = (mean[0] + mean[1] + mean[2]) / 3;
  cv::Mat lit;
  target.colour(bounds).convertTo(lit, -1, std::clamp(level / std::max(1.0, own), 0.6, 1.6));
  lit.copyTo(target.colour(bounds), mine);
}

// The checks both renderers make of the ball and the lens.
void check(const RealFrameOptions& o) {
  if (!(o.ball_diameter > 0)) throw std::invalid_argument("the ball's diameter must be positive");
  if (!(o.horizontal_fov_deg > 10 && o.horizontal_fov_deg < 170))
    throw std::invalid_argument("the field of view must lie between 10 and 170 degrees");
}

// A ball mesh scaled to the diameter: the generated football where none is named.
Mesh ball_mesh(const std::string& path, double diameter) {
  return path.empty() ? make_football(diameter) : fitted(path, cv::Matx44d::eye(), diameter, false);
}

}  // namespace

BallRepainter::BallRepainter(Export frames, RepaintOptions options)
    : frames_(std::move(frames)), options_(std::move(options)) {
  check(options_);
  if (!(options_.cover >= 1 && options_.cover <= 2))
    throw std::invalid_argument("cover: 1 to 2 times the old ball's box");
  ball_ = ball_mesh(options_.ball_mesh, options_.ball_diameter);
  std::vector<ImageEntry> kept;
  for (ImageEntry& e : frames_.images) {
    size_t balls = 0;
    cv::Rect2d box;
    for (const Annotation& a : e.annotations) balls += paintable_box(a, e.width, e.height, box);
    if (balls == 0) continue;
    paintable_ += balls;
    kept.push_back(std::move(e));
  }
  frames_.images = std::move(kept);
  if (frames_.images.empty())
    throw InputError({frames_.path, 0},
                     "no labelled ball to paint over (concealed balls, balls under 4 px and balls "
                     "cut by the border are left as they are)");
}

Scene BallRepainter::render(std::mt19937_64& rng) const {
  const ImageEntry& e = frames_.images[rng() % frames_.images.size()];
  const std::string path = image_path(e);
  const cv::Mat frame = cv::imread(path, cv::IMREAD_COLOR);
  if (frame.empty()) throw InputError({path, 0}, "image cannot be read");
  const CameraProfile camera{frame.cols, frame.rows, options_.horizontal_fov_deg, options_.k1,
                             options_.k2};
  const double f = camera.focal_px();
  const CameraPose pose;  // at the origin: the world is the camera's axes (x right, y down)
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  frame.copyTo(target.colour);
  const cv::Rect image(0, 0, frame.cols, frame.rows);
  Scene scene;
  int id = kFirstLabelled;
  for (const Annotation& a : e.annotations) {
    cv::Rect2d box;
    if (!paintable_box(a, frame.cols, frame.rows, box)) {
      scene.annotations.push_back(a);
      continue;
    }
    // The ball's centre on the ray through the box's centre, at the distance where it spans
    // `cover` x the box's larger side (its shorter one where the old ball was smeared, which the
    // new one then is too): f x D / distance pixels near the axis, then corrected once by the
    // same side of its measured outline (off the axis a sphere looks larger, and the lens
    // squeezes it).
    const cv::Point2d centre(box.x + box.width / 2, box.y + box.height / 2);
    const cv::Vec3d ray = ray_through(camera, centre);
    bool smear_along_x = true;
    const int smear = smear_length(a, box, smear_along_x);
    const auto side = [&](double width, double height) {
      return smear > 0 ? std::min(width, height) : std::max(width, height);
    };
    const double wanted = options_.cover * side(box.width, box.height);
    const cv::Matx44d turn = random_turn(rng);
    double distance = f * options_.ball_diameter / wanted;
    const cv::Rect measured =
        screen_bounds(ball_, translation(ray * distance) * turn, camera, pose);
    if (measured.width > 0) distance *= side(measured.width, measured.height) / wanted;
    const cv::Matx44d to_world = translation(ray * distance) * turn;
    draw_mesh(ball_, to_world, id, camera, pose, random_sun(rng, {0, -1, 0}), target);
    const cv::Rect bounds = screen_bounds(ball_, to_world, camera, pose) & image;
    const cv::Mat mine = bounds.empty() ? cv::Mat() : cv::Mat(target.ids(bounds) == id);
    if (mine.empty() || cv::countNonZero(mine) == 0) {
      scene.annotations.push_back(a);
      continue;
    }
    // The frame's exposure there: a ball in shade stays in shade.
    bring_to_level(target, bounds, mine, ball_level(frame, box));
    cv::Rect tight = cv::boundingRect(mine) + bounds.tl();
    if (smear > 0) tight = smear_ball(target, frame, tight, id, smear_along_x, smear);
    Annotation painted = a;
    painted.vector = {{double(tight.x), double(tight.y)},
                      {double(tight.x + tight.width), double(tight.y + tight.height)}};
    painted.blurred = smear > 0;  // smeared as the old ball was, else drawn sharp
    scene.annotations.push_back(painted);
    ++id;
  }
  smooth_object_edges(target);
  scene.image = target.colour;
  return scene;
}

// ---------------------------------------------------------------------------------------------
// Real frames with more balls

namespace {

// Where the balls lie, in the camera's frame (x right, y down, z ahead). A sphere's outline is a
// cone of rays about the ray to its centre, of half-angle asin(r / distance); the rays through
// the middles of a box's four sides are taken to lie on it (they touch the outline where it is
// widest and tallest), so their mean is the axis and their mean angle from it the half-angle.
// Through a fisheye the box's centre is not the centre's image, nor its width the diameter's.
std::vector<cv::Vec3d> ball_centres(const std::vector<cv::Rect2d>& balls,
                                    const CameraProfile& camera, double diameter) {
  std::vector<cv::Vec3d> centres;
  for (const cv::Rect2d& b : balls) {
    const cv::Point2d c(b.x + b.width / 2, b.y + b.height / 2);
    const cv::Vec3d sides[4] = {
        ray_through(camera, {b.x, c.y}), ray_through(camera, {b.br().x, c.y}),
        ray_through(camera, {c.x, b.y}), ray_through(camera, {c.x, b.br().y})};
    const cv::Vec3d axis = cv::normalize(sides[0] + sides[1] + sides[2] + sides[3]);
    double half_angle = 0;
    for (const cv::Vec3d& side : sides)
      half_angle += std::acos(std::clamp(axis.dot(side), -1.0, 1.0)) / 4;
    if (!(half_angle > 0)) continue;
    centres.push_back(axis * (diameter / 2 / std::sin(half_angle)));
  }
  return centres;
}

// The world's up in the camera's frame, for a camera tilted below the horizon without roll.
cv::Vec3d up_seen_at(double tilt) {
  return {0, -std::cos(tilt), -std::sin(tilt)};
}

// The camera at `height` above the world's ground z = 0, looking along +y, tilted down by `tilt`.
CameraPose pose_of(const FramePose& p) {
  const double t = radians(p.tilt_deg);
  CameraPose pose;
  // The camera's axes in the world's, as rows: x right, y down the image, z ahead.
  pose.world_to_camera =
      cv::Matx33d(1, 0, 0, 0, -std::sin(t), -std::cos(t), 0, std::cos(t), -std::sin(t));
  pose.position = {0, 0, p.height_m};
  return pose;
}

}  // namespace

FramePose fit_frame_pose(const std::vector<cv::Rect2d>& balls, const CameraProfile& camera,
                         double diameter, double prior_height) {
  const std::vector<cv::Vec3d> centres = ball_centres(balls, camera, diameter);
  FramePose best;
  best.balls = int(centres.size());
  if (centres.empty()) return best;
  // Each ball puts the camera at r - up . centre above the ground; the heights the balls give
  // should agree, and meet the prior where they leave it free (its weight is far below what a
  // centimetre of disagreement between balls costs, so that two balls or more decide). Two
  // unknowns: a search over the tilt in 0.05 degree steps, the height in closed form (exact
  // enough, and simpler than a solver).
  const double r = diameter / 2, prior_weight = 1e-4, n = double(centres.size());
  double best_cost = 1e300;
  for (int step = -600; step <= 1780; ++step) {
    const double tilt_deg = step * 0.05;
    const cv::Vec3d up = up_seen_at(radians(tilt_deg));
    double sum = 0, sum_squares = 0;
    for (const cv::Vec3d& c : centres) {
      const double h = r - up.dot(c);
      sum += h, sum_squares += h * h;
    }
    const double height = (sum + prior_weight * prior_height) / (n + prior_weight);
    const double spread = sum_squares - 2 * height * sum + n * height * height;
    const double cost = spread + prior_weight * (height - prior_height) * (height - prior_height);
    if (cost < best_cost) {
      best_cost = cost;
      best.height_m = height, best.tilt_deg = tilt_deg;
      best.rms_m = std::sqrt(std::max(0.0, spread) / n);
    }
  }
  return best;
}

namespace {

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

}  // namespace

PlaceOptions place_options_from(const SceneConfig& scene) {
  PlaceOptions o;
  o.ball_mesh = scene.ball_mesh, o.ball_diameter = scene.ball_diameter;
  o.horizontal_fov_deg = scene.camera.horizontal_fov_deg;
  o.k1 = scene.camera.k1, o.k2 = scene.camera.k2;
  o.count = scene.ball_count, o.distance = scene.ball_distance;
  o.camera_height = scene.camera_height, o.camera_tilt = scene.camera_tilt;
  return o;
}

BallPlacer::BallPlacer(Export frames, PlaceOptions options) : options_(std::move(options)) {
  check(options_);
  if (!(options_.count.min >= 1 && options_.count.max >= options_.count.min))
    throw std::invalid_argument("count: at least one new ball a frame");
  if (!(options_.distance.min > 0 && options_.distance.max > options_.distance.min))
    throw std::invalid_argument("distance: a range of metres above 0");
  if (options_.ball_meshes.empty()) options_.ball_meshes = {options_.ball_mesh};
  for (const std::string& mesh : options_.ball_meshes)
    balls_.push_back(ball_mesh(mesh, options_.ball_diameter));
  const Range& heights = options_.camera_height;
  for (ImageEntry& e : frames.images) {
    const auto sharp_balls = [&] {
      std::vector<cv::Rect2d> balls;
      cv::Rect2d box;
      for (const Annotation& a : e.annotations)
        if (!a.blurred && paintable_box(a, e.width, e.height, box)) balls.push_back(box);
      return balls;
    };
    if (sharp_balls().empty()) continue;
    if (e.width <= 0 || e.height <= 0) {  // the lens needs the frame's size (the line format
                                          // does not record it): from the file's header
      const std::string path = image_path(e);
      const ImageHeader header = inspect_image_bytes(read_file_bytes(path));
      if (header.width <= 0 || header.height <= 0)
        throw InputError({path, 0}, "not a JPEG or PNG image");
      e.width = header.width, e.height = header.height;
    }
    const std::vector<cv::Rect2d> balls = sharp_balls();  // now clear of the known border
    if (balls.empty()) continue;
    const CameraProfile camera{e.width, e.height, options_.horizontal_fov_deg, options_.k1,
                               options_.k2};
    const FramePose pose =
        fit_frame_pose(balls, camera, options_.ball_diameter, (heights.min + heights.max) / 2);
    if (pose.height_m < heights.min || pose.height_m > heights.max ||
        pose.tilt_deg < options_.camera_tilt.min || pose.tilt_deg > options_.camera_tilt.max)
      continue;
    frames_.push_back({std::move(e), pose, balls[0]});
  }
  if (frames_.empty())
    throw InputError({frames.path, 0},
                     "no frame to place balls in: each needs a sharp, whole labelled ball that "
                     "puts the camera " +
                         number(heights.min) + "-" + number(heights.max) +
                         " m above the ground and " + number(options_.camera_tilt.min) + "-" +
                         number(options_.camera_tilt.max) + " degrees below the horizon");
}

// The least mean green level of the frame where a ball is placed. In every tenth robocup_ml frame,
// the grass below the middle has a mean green of 67 at the 5th percentile (129 the median), the
// bottom-left corner 0 at the median (the vignette).
constexpr double kDarkestGround = 30;

Scene BallPlacer::render(std::mt19937_64& rng) const {
  const Frame& f = frames_[rng() % frames_.size()];
  const ImageEntry& e = f.entry;
  const std::string path = image_path(e);
  const cv::Mat frame = cv::imread(path, cv::IMREAD_COLOR);
  if (frame.empty()) throw InputError({path, 0}, "image cannot be read");
  if (frame.cols != e.width || frame.rows != e.height)
    throw InputError(e.where, "the export gives " + std::to_string(e.width) + "x" +
                                  std::to_string(e.height) + " for " + e.name + ", the image is " +
                                  std::to_string(frame.cols) + "x" + std::to_string(frame.rows));
  const CameraProfile camera{frame.cols, frame.rows, options_.horizontal_fov_deg, options_.k1,
                             options_.k2};
  const CameraPose pose = pose_of(f.pose);
  const cv::Vec3d up = up_seen_at(radians(f.pose.tilt_deg));
  constexpr int kGround = 0;  // every pixel of the frame may take a shadow
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  frame.copyTo(target.colour);
  target.ids.setTo(kGround);
  const cv::Rect image(0, 0, frame.cols, frame.rows);
  std::vector<cv::Rect> taken;  // the labelled objects and the new balls, a little larger
  for (const Annotation& a : e.annotations) {
    if (!a.in_image || a.vector.empty()) continue;
    std::vector<cv::Point2f> points;
    for (const Point& p : a.vector) points.emplace_back(float(p.x), float(p.y));
    const cv::Rect box = cv::boundingRect(points);
    taken.emplace_back(box.x - 3, box.y - 3, box.width + 6, box.height + 6);
  }
  Scene scene;
  scene.annotations = e.annotations;
  const double level = ball_level(frame, f.reference_ball);
  const int balls = count_in(rng, options_.count);
  int id = kFirstLabelled;
  for (int k = 0; k < balls; ++k)
    for (int attempt = 0; attempt < 30; ++attempt) {
      // Where the ray through a random pixel meets the ground, within the distances.
      const cv::Point2d pixel(uniform(rng, 0, frame.cols), uniform(rng, 0, frame.rows));
      const cv::Vec3d ray = ray_through(camera, pixel);
      const double down = -up.dot(ray);
      if (down < 1e-3) continue;  // at or above the horizon
      const cv::Vec3d ground = ray * (f.pose.height_m / down);
      const double distance = cv::norm(ground);
      if (distance < options_.distance.min || distance > options_.distance.max) continue;
      const cv::Vec3d at = pose.position + pose.world_to_camera.t() * ground;  // z = 0
      const cv::Matx44d to_world =
          translation(cv::Vec3d(at[0], at[1], options_.ball_diameter / 2)) * random_turn(rng);
      const Mesh& ball = balls_[rng() % balls_.size()];
      const cv::Rect bounds = screen_bounds(ball, to_world, camera, pose);
      const cv::Rect inner(2, 2, frame.cols - 4, frame.rows - 4);
      if (bounds.area() < 16 || (bounds & inner) != bounds) continue;
      const bool clear = std::none_of(taken.begin(), taken.end(),
                                      [&](const cv::Rect& t) { return (t & bounds).area() > 0; });
      if (!clear) continue;
      // Not in the lens's black vignette (robocup_ml's fisheye corners), where no ground shows.
      if (cv::mean(frame(bounds))[1] < kDarkestGround) continue;
      const Light light = random_sun(rng, {0, 0, 1});
      draw_shadow(ball, to_world, 0, kGround, camera, pose, light, target);
      draw_mesh(ball, to_world, id, camera, pose, light, target);
      const cv::Mat mine = target.ids(bounds) == id;
      if (cv::countNonZero(mine) == 0) continue;
      bring_to_level(target, bounds, mine, level * uniform(rng, 0.85, 1.15));
      const cv::Rect tight = cv::boundingRect(mine) + bounds.tl();
      Annotation placed;
      placed.type = "ball";
      placed.in_image = true;
      placed.vector = {{double(tight.x), double(tight.y)},
                       {double(tight.x + tight.width), double(tight.y + tight.height)}};
      scene.annotations.push_back(placed);
      taken.emplace_back(bounds.x - 3, bounds.y - 3, bounds.width + 6, bounds.height + 6);
      ++id;
      break;
    }
  smooth_object_edges(target);
  scene.image = target.colour;
  return scene;
}

}  // namespace xyolo::dataset
