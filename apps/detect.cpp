// xyolo detect MODEL IMAGES... [-o DIR] [--json]: detections per image, drawn or as JSON lines.
#include <filesystem>
#include <iostream>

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

static int run_detect(const DetectOptions& o) {
  const ModelFiles files = resolve_model(o.model);
  infer::Detector detector(files.cfg, files.weights);
  const std::vector<std::string> names = class_names(files, detector.classes());
  const infer::Thresholds thresholds = o.runtime.thresholds(files);
  if (!o.out.empty()) fs::create_directories(o.out);
  for (const std::string& path : o.images) {
    cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty()) throw std::runtime_error(path + ": image cannot be read");
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const auto detections = detector.detect(rgb.data, rgb.cols, rgb.rows, thresholds);
    if (o.runtime.json) {
      nlohmann::json line = {{"image", path},
                             {"width", bgr.cols},
                             {"height", bgr.rows},
                             {"detections", nlohmann::json::array()}};
      for (const auto& d : detections)
        line["detections"].push_back({{"class", d.cls},
                                      {"name", names[d.cls]},
                                      {"confidence", d.confidence},
                                      {"box", {d.box.x1, d.box.y1, d.box.x2, d.box.y2}}});
      std::cout << line.dump() << "\n";
    } else {
      std::cout << path << ": " << detections.size() << " detection(s)\n";
      for (const auto& d : detections)
        std::printf("  %-10s %5.1f%%  %7.1f %7.1f %7.1f %7.1f\n", names[d.cls].c_str(),
                    100 * d.confidence, d.box.x1, d.box.y1, d.box.x2, d.box.y2);
    }
    if (!o.out.empty()) {
      std::vector<dataset::LabelBox> boxes;
      for (const auto& d : detections)
        boxes.push_back({d.cls, (d.box.x1 + d.box.x2) / 2 / bgr.cols,
                         (d.box.y1 + d.box.y2) / 2 / bgr.rows, (d.box.x2 - d.box.x1) / bgr.cols,
                         (d.box.y2 - d.box.y1) / bgr.rows});
      dataset::draw_boxes(bgr, boxes, names);
      dataset::write_image_atomically(
          (fs::path(o.out) / fs::path(path).filename()).replace_extension(".png").string(), bgr);
    }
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
