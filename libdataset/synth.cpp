#include "xyolo/dataset/synth.h"

#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/draw.h"

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "parallel.h"
#include "xyolo/dataset/progress.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {
namespace {

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * (1.0 / 9007199254740992.0);
}
bool chance(std::mt19937_64& rng, double p) {
  return uniform(rng, 0, 1) < p;
}

// Field scale at image row y: 0 at the horizon, 1 at the bottom edge (a flat ground plane).
double depth_scale(double y, double horizon, int height) {
  return std::max(0.02, (y - horizon) / (height - horizon));
}

void draw_field(cv::Mat& img, int horizon, std::mt19937_64& rng) {
  const cv::Scalar wall(uniform(rng, 60, 200), uniform(rng, 60, 200), uniform(rng, 60, 200));
  img(cv::Rect(0, 0, img.cols, horizon)).setTo(wall);
  const double hue_shift = uniform(rng, -15, 15);
  const cv::Scalar green(uniform(rng, 20, 60), uniform(rng, 110, 170) + hue_shift,
                         uniform(rng, 20, 60));
  cv::Mat field = img(cv::Rect(0, horizon, img.cols, img.rows - horizon));
  field.setTo(green);
  // Mowing stripes, wider towards the camera.
  for (double y = 0, k = 0; y < field.rows; ++k) {
    const double stripe = 6 + 40 * (y / field.rows);
    if (int(k) % 2)
      field(cv::Rect(0, int(y), field.cols, std::min(int(stripe) + 1, field.rows - int(y)))) +=
          cv::Scalar(8, 14, 8);
    y += stripe;
  }
  cv::Mat grain(field.size(), CV_16SC3);
  cv::RNG grain_rng(
      rng());  // not cv::theRNG(): that one is per thread, so output would depend on threads
  grain_rng.fill(grain, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(uniform(rng, 4, 12)));
  cv::Mat field16;
  field.convertTo(field16, CV_16SC3);
  field16 += grain;
  field16.convertTo(field, CV_8UC3);
  // White field lines: a side line, a centre line towards the horizon and a circle arc.
  const cv::Scalar white(235, 240, 235);
  const int bottom = img.rows - 1;
  const double vanish_x = uniform(rng, 0.2, 0.8) * img.cols;
  for (int i = 0; i < 3; ++i) {
    const double x0 = uniform(rng, -0.5, 1.5) * img.cols;
    cv::line(img, {int(vanish_x + (x0 - vanish_x) * 0.05), horizon + 2}, {int(x0), bottom}, white,
             std::max(1, int(img.rows / 90.0)), cv::LINE_AA);
  }
  const int line_y = int(uniform(rng, horizon + 10, bottom));
  cv::line(img, {0, line_y}, {img.cols, line_y + int(uniform(rng, -20, 20))}, white,
           std::max(1, int(6 * depth_scale(line_y, horizon, img.rows))), cv::LINE_AA);
  const cv::Point centre(int(uniform(rng, 0, img.cols)),
                         int(uniform(rng, horizon + 20, bottom + 100)));
  cv::ellipse(img, centre, {int(uniform(rng, 60, 200)), int(uniform(rng, 15, 60))}, 0, 0, 360,
              white, std::max(1, int(4 * depth_scale(centre.y, horizon, img.rows))), cv::LINE_AA);
}

// A white post from its foot up; returns its 4 corners as ImageTagger stores them, in a random
// order.
std::vector<Point> draw_goalpost(cv::Mat& img, double foot_x, double foot_y, double horizon,
                                 std::mt19937_64& rng) {
  const double s = depth_scale(foot_y, horizon, img.rows);
  const double width = std::max(2.0, 18 * s * uniform(rng, 0.8, 1.2));
  const double height = (foot_y - horizon) * uniform(rng, 1.2, 2.2) + 10;
  const double lean = uniform(rng, -0.08, 0.08) * height;
  std::vector<Point> corners = {{foot_x - width / 2, foot_y},
                                {foot_x + width / 2, foot_y},
                                {foot_x + width / 2 + lean, foot_y - height},
                                {foot_x - width / 2 + lean, foot_y - height}};
  std::vector<cv::Point> polygon;
  for (const Point& p : corners)
    polygon.emplace_back(int(std::lround(p.x * 16)), int(std::lround(p.y * 16)));
  const double grey = uniform(rng, 215, 250);
  cv::fillConvexPoly(img, polygon, cv::Scalar(grey, grey, grey), cv::LINE_AA, 4);
  // A shaded side, so the post is not a flat sticker.
  std::vector<cv::Point> side = {polygon[0],
                                 {(polygon[0].x + polygon[1].x) / 2, polygon[0].y},
                                 {(polygon[3].x + polygon[2].x) / 2, polygon[3].y},
                                 polygon[3]};
  cv::fillConvexPoly(img, side, cv::Scalar(grey - 40, grey - 40, grey - 35), cv::LINE_AA, 4);
  for (Point& p : corners)
    p = {std::clamp(std::round(p.x), 0.0, double(img.cols)),
         std::clamp(std::round(p.y), 0.0, double(img.rows))};
  for (size_t i = corners.size(); i > 1; --i) std::swap(corners[i - 1], corners[rng() % i]);
  return corners;
}

void draw_ball(cv::Mat& img, cv::Point2d centre, double radius, std::mt19937_64& rng) {
  const cv::Point c(int(std::lround(centre.x * 16)), int(std::lround(centre.y * 16)));
  const int r = int(std::lround(radius * 16));
  cv::circle(img, {c.x, c.y + int(radius * 10)}, r, cv::Scalar(20, 60, 20), -1, cv::LINE_AA,
             4);  // shadow
  cv::circle(img, c, r, cv::Scalar(245, 245, 245), -1, cv::LINE_AA, 4);
  // Dark patches, as on a classic football; clipped to the ball by drawing inside a mask.
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
  cv::circle(mask, c, r, 255, -1, cv::LINE_AA, 4);
  cv::Mat patches = img.clone();
  const double turn = uniform(rng, 0, 2 * CV_PI);
  for (int k = 0; k < 6; ++k) {
    const double a = turn + k * 2 * CV_PI / 5, d = k == 5 ? 0 : radius * 0.75;
    cv::circle(patches,
               {int(std::lround((centre.x + d * std::cos(a)) * 16)),
                int(std::lround((centre.y + d * std::sin(a)) * 16))},
               int(radius * 0.32 * 16), cv::Scalar(30, 30, 30), -1, cv::LINE_AA, 4);
  }
  patches.copyTo(img, mask);
}

Annotation box_annotation(const std::string& type, double x1, double y1, double x2, double y2,
                          const cv::Mat& img) {
  Annotation a;
  a.type = type;
  a.vector = {{std::clamp(std::round(x1), 0.0, double(img.cols)),
               std::clamp(std::round(y1), 0.0, double(img.rows))},
              {std::clamp(std::round(x2), 0.0, double(img.cols)),
               std::clamp(std::round(y2), 0.0, double(img.rows))}};
  return a;
}

}  // namespace

Scene FlatSceneRenderer::render(std::mt19937_64& rng) const {
  Scene scene;
  scene.image = cv::Mat(height_, width_, CV_8UC3);
  const int horizon = int(uniform(rng, 0.15, 0.45) * height_);
  draw_field(scene.image, horizon, rng);
  const bool negative = chance(rng, 0.1);
  const int posts = negative ? 0 : int(uniform(rng, 0, 2.99));
  double gap = uniform(rng, 0.3, 0.7) * width_;
  const double first_x = uniform(rng, -0.2, 1.0) * width_;
  const double foot_y = uniform(rng, horizon + 8, height_ * 1.05);
  for (int p = 0; p < posts; ++p) {
    const double x = first_x + p * gap, y = foot_y + uniform(rng, -4, 4);
    if (x < -10 || x > width_ + 10) continue;
    Annotation a;
    a.type = "goalpost";
    a.vector = draw_goalpost(scene.image, x, y, horizon, rng);
    scene.annotations.push_back(a);
  }
  if (chance(rng, 0.3)) {  // a robot: dark box standing on the field
    const double y = uniform(rng, horizon + 10, height_), s = depth_scale(y, horizon, height_);
    const double x = uniform(rng, 0, width_), w = 60 * s + 4, h = 110 * s + 6;
    cv::rectangle(scene.image, cv::Rect(int(x - w / 2), int(y - h), int(w), int(h)),
                  cv::Scalar(40, 40, 45), -1);
    scene.annotations.push_back(
        box_annotation("robot", x - w / 2, y - h, x + w / 2, y, scene.image));
  }
  if (!negative && chance(rng, 0.9)) {
    const double y = uniform(rng, horizon + 6, height_ * 0.98);
    const double radius =
        std::max(2.5, 30 * depth_scale(y, horizon, height_) * uniform(rng, 0.8, 1.2));
    const double x = uniform(rng, radius, width_ - radius);
    draw_ball(scene.image, {x, y - radius}, radius, rng);
    scene.annotations.push_back(
        box_annotation("ball", x - radius, y - 2 * radius, x + radius, y, scene.image));
  } else {
    Annotation absent;
    absent.type = "ball";
    absent.in_image = false;
    scene.annotations.push_back(absent);
  }
  if (chance(rng, 0.25)) {  // camera shake
    const int length = int(uniform(rng, 3, 9));
    cv::Mat kernel = cv::Mat::zeros(length, length, CV_32F);
    cv::line(kernel, {0, int(uniform(rng, 0, length))}, {length - 1, int(uniform(rng, 0, length))},
             1.0f);
    kernel /= std::max(1.0, cv::sum(kernel)[0]);
    cv::filter2D(scene.image, scene.image, -1, kernel);
    for (Annotation& a : scene.annotations) a.blurred = a.in_image;
  }
  return scene;
}

void write_synthetic_export(const std::string& dir, const SynthOptions& options,
                            const SceneRenderer& renderer) {
  if (options.count < 1) throw std::invalid_argument("synth: -n must be at least 1");
  const fs::path out = fs::absolute(dir).lexically_normal();
  if (fs::exists(out)) throw std::runtime_error(out.string() + " exists: choose another -o");
  remove_leftovers_of_killed_runs(out.string());
  const fs::path temporary = temporary_sibling(out.string(), "partial");
  fs::remove_all(temporary);
  fs::create_directories(temporary / "images");
  std::vector<std::string> entries(size_t(options.count));
  std::vector<cv::Mat> previews(std::min<size_t>(entries.size(), 12));
  Progress progress("synth", entries.size(), options.progress);
  try {
    parallel_for(entries.size(), options.threads, [&](size_t i) {
      std::mt19937_64 rng(options.seed * 1000003u +
                          i);  // per scene, so threads do not change the output
      const Scene scene = renderer.render(rng);
      char name[64];
      std::snprintf(name, sizeof name, "%d-synth_%05zu.jpg",
                    9000 + int(i % size_t(std::max(1, options.imagesets))), i);
      if (!cv::imwrite((temporary / "images" / name).string(), scene.image,
                       {cv::IMWRITE_JPEG_QUALITY, 92}))
        throw std::runtime_error(std::string("cannot write ") + name + ": " + std::strerror(errno));
      std::ostringstream y;
      y << "  " << name << ":\n    width: " << scene.image.cols
        << "\n    height: " << scene.image.rows << "\n    id: " << i << "\n    annotations:\n";
      for (const Annotation& a : scene.annotations) {
        y << "    - {type: " << a.type << ", in_image: " << (a.in_image ? "true" : "false");
        if (a.in_image) {
          y << ", blurred: " << (a.blurred ? "true" : "false")
            << ", concealed: " << (a.concealed ? "true" : "false") << ", vector: [";
          for (size_t k = 0; k < a.vector.size(); ++k)
            y << (k ? "," : "") << "[" << a.vector[k].x << "," << a.vector[k].y << "]";
          y << "]";
        }
        y << "}\n";
      }
      entries[i] = y.str();
      if (i < previews.size()) {
        previews[i] = scene.image.clone();
        draw_annotations(previews[i], scene.annotations);
      }
      progress.advance();
    });
  } catch (...) {
    fs::remove_all(temporary);
    throw;
  }
  progress.finish();
  std::ofstream yaml(temporary / "annotations.yaml");
  yaml << "# Synthetic RoboCup scenes drawn by xyolo synth (seed " << options.seed
       << ")\nimages:\n";
  for (const std::string& e : entries) yaml << e;
  yaml.close();
  if (!yaml) {
    fs::remove_all(temporary);
    throw std::runtime_error(std::string("cannot write annotations.yaml: ") + std::strerror(errno));
  }
  try {
    write_image_atomically(
        (temporary / "preview.png").string(),
        tile_images(previews, 4, {320, 320 * previews[0].rows / previews[0].cols}));
  } catch (...) {
    fs::remove_all(temporary);
    throw;
  }
  fs::create_directories(out.parent_path());
  fs::rename(temporary, out);
}

}  // namespace xyolo::dataset
