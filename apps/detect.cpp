// xyolo detect MODEL IMAGES... [-o DIR] [--json]: detections per image, drawn or as JSON lines.
#include <atomic>
#include <filesystem>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "model_files.h"
#include "runtime_options.h"
#include "xyolo/dataset/draw.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct DetectOptions {
  ModelOptions model;
  RuntimeOptions runtime;
  std::vector<std::string> images;
  std::string out;
};

struct ImageResult {
  int width = 0, height = 0;
  std::vector<infer::Detection> detections;
  cv::Mat drawn;  // only with -o
};

static ImageResult detect_one(infer::Detector& detector, const std::string& path,
                              const infer::Thresholds& t, const std::vector<std::string>& names,
                              bool draw) {
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error(path + ": image cannot be read");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ImageResult result{bgr.cols, bgr.rows, detector.detect(rgb.data, rgb.cols, rgb.rows, t), {}};
  if (draw) {
    std::vector<dataset::LabelBox> boxes;
    for (const auto& d : result.detections)
      boxes.push_back({d.cls, (d.box.x1 + d.box.x2) / 2 / bgr.cols,
                       (d.box.y1 + d.box.y2) / 2 / bgr.rows, (d.box.x2 - d.box.x1) / bgr.cols,
                       (d.box.y2 - d.box.y1) / bgr.rows});
    dataset::draw_boxes(bgr, boxes, names);
    result.drawn = bgr;
  }
  return result;
}

static void print(const std::string& path, const ImageResult& r,
                  const std::vector<std::string>& names, bool json) {
  if (json) {
    nlohmann::json line = {{"image", path},
                           {"width", r.width},
                           {"height", r.height},
                           {"detections", nlohmann::json::array()}};
    for (const auto& d : r.detections)
      line["detections"].push_back({{"class", d.cls},
                                    {"name", names[d.cls]},
                                    {"confidence", d.confidence},
                                    {"box", {d.box.x1, d.box.y1, d.box.x2, d.box.y2}}});
    std::cout << line.dump() << "\n";
    return;
  }
  std::cout << path << ": " << r.detections.size() << " detection(s)\n";
  for (const auto& d : r.detections)
    std::printf("  %-10s %5.1f%%  %7.1f %7.1f %7.1f %7.1f\n", names[d.cls].c_str(),
                100 * d.confidence, d.box.x1, d.box.y1, d.box.x2, d.box.y2);
}

// Images are shared out to --threads detectors; results print in the order the images were given.
static int run_detect(const DetectOptions& o) {
  if (o.runtime.threads < 1) throw std::invalid_argument("--threads must be at least 1");
  const ModelFiles files = resolve_model(o.model);
  std::vector<std::unique_ptr<infer::Detector>> detectors;
  for (int t = 0; t < std::min<int>(o.runtime.threads, int(o.images.size())) || detectors.empty();
       ++t)
    detectors.push_back(std::make_unique<infer::Detector>(files.cfg, files.weights));
  const std::vector<std::string> names = class_names(files, detectors[0]->classes());
  const infer::Thresholds thresholds = o.runtime.thresholds(files);
  if (!o.out.empty()) fs::create_directories(o.out);
  std::vector<ImageResult> results(o.images.size());
  std::vector<std::exception_ptr> failures(o.images.size());
  std::atomic<size_t> next{0};
  auto work = [&](infer::Detector& detector) {
    for (size_t i; (i = next++) < o.images.size();) try {
        results[i] = detect_one(detector, o.images[i], thresholds, names, !o.out.empty());
      } catch (...) {
        failures[i] = std::current_exception();
      }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < detectors.size(); ++t) pool.emplace_back(work, std::ref(*detectors[t]));
  work(*detectors[0]);
  for (auto& t : pool) t.join();
  for (size_t i = 0; i < o.images.size(); ++i) {
    if (failures[i]) std::rethrow_exception(failures[i]);
    print(o.images[i], results[i], names, o.runtime.json);
    if (!o.out.empty())
      dataset::write_image_atomically(
          (fs::path(o.out) / fs::path(o.images[i]).filename()).replace_extension(".png").string(),
          results[i].drawn);
  }
  return 0;
}

void add_detect(CLI::App& app, Run& run) {
  auto o = std::make_shared<DetectOptions>();
  CLI::App* c = app.add_subcommand("detect", "detect balls and goal posts in images");
  add_model_options(*c, o->model, false);
  c->add_option("model_and_images", o->images,
                "MODEL then IMAGES... (with --cfg/--weights: IMAGES...)")
      ->required();
  c->add_option("-o,--out", o->out, "draw the detections into this folder");
  add_runtime_options(*c, o->runtime);
  c->callback([o, &run] {
    if (o->model.cfg.empty()) {
      o->model.model = o->images.front();
      o->images.erase(o->images.begin());
    }
    run = [o] { return run_detect(*o); };
  });
}

}  // namespace xyolo::apps
