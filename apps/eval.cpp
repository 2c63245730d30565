// xyolo eval MODEL DATASET: mAP@0.5 and P/R/F1/IoU at --thresh on the dataset's test list, with
// AlexeyAB's `detector map` rules (detections above 0.005 after NMS).
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "model_files.h"
#include "runtime_options.h"
#include "xyolo/dataset/progress.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/infer/evaluate.h"

namespace xyolo::apps {

struct EvalOptions {
  ModelOptions model;
  RuntimeOptions runtime;
  std::vector<std::string> args;  // [MODEL] DATASET
  std::string dataset;
  int points = 0;
  float iou = .5f;
  bool quiet = false;
};

static int run_eval(EvalOptions o) {
  const ModelFiles files = resolve_model(o.model);
  dataset::ReadOptions read;
  read.darknet_lists = {"valid"};
  const dataset::Export data = dataset::read_darknet(o.dataset, read);
  if (data.images.empty())
    throw std::runtime_error(o.dataset + ": the test list (valid= in obj.data) is empty");
  infer::Detector first(files.cfg, files.weights);
  const std::vector<std::string> names = class_names(files, first.classes());
  infer::Thresholds scoring{.005f, o.runtime.nms >= 0 ? o.runtime.nms : files.thresholds.nms};

  std::vector<infer::ImageEvaluation> images(data.images.size());
  dataset::Progress progress("eval", images.size(), o.quiet ? nullptr : &std::cerr);
  std::atomic<size_t> next{0};
  auto work = [&](infer::Detector& detector) {
    for (size_t i; (i = next++) < images.size();) {
      const auto& entry = data.images[i];
      const std::string path =
          entry.images_dir.empty() ? entry.name : entry.images_dir + "/" + entry.name;
      cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR), rgb;
      if (bgr.empty()) throw std::runtime_error(path + ": image cannot be read");
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      images[i].detections = detector.detect(rgb.data, rgb.cols, rgb.rows, scoring);
      for (const auto& a : entry.annotations) {
        const auto found = std::find(names.begin(), names.end(), a.type);
        const int cls = found == names.end() ? -1 : int(found - names.begin());
        images[i].truths.push_back({cls,
                                    {float(a.vector[0].x), float(a.vector[0].y),
                                     float(a.vector[1].x), float(a.vector[1].y)}});
      }
      progress.advance();
    }
  };
  std::vector<std::thread> pool;
  std::vector<std::unique_ptr<infer::Detector>> detectors;
  for (int t = 1; t < o.runtime.threads; ++t)
    detectors.push_back(std::make_unique<infer::Detector>(files.cfg, files.weights));
  for (auto& d : detectors) pool.emplace_back(work, std::ref(*d));
  work(first);
  for (auto& t : pool) t.join();
  progress.finish();

  infer::EvaluationOptions options;
  options.points = o.points;
  options.iou_threshold = o.iou;
  options.thresh = o.runtime.thresh >= 0 ? o.runtime.thresh : files.thresholds.confidence;
  const infer::Evaluation e = infer::evaluate(images, names, options);
  if (o.runtime.json) {
    nlohmann::json json = {{"map50", e.map},
                           {"per_class", nlohmann::json::array()},
                           {"precision", e.precision},
                           {"recall", e.recall},
                           {"f1", e.f1},
                           {"avg_iou", e.average_iou}};
    for (const auto& c : e.per_class)
      json["per_class"].push_back({{"name", c.name}, {"ap50", c.ap}, {"truths", c.truths}});
    std::cout << json.dump() << "\n";
    return 0;
  }
  std::printf("%zu test images\n%-12s %8s %7s %5s %5s\n", images.size(), "class", "AP@0.5",
              "truths", "TP", "FP");
  for (const auto& c : e.per_class)
    std::printf("%-12s %7.2f%% %7d %5d %5d\n", c.name.c_str(), 100 * c.ap, c.truths, c.tp, c.fp);
  std::printf("mAP@0.5 = %.2f%% (%s)\n", 100 * e.map,
              o.points ? (std::to_string(o.points) + "-point").c_str() : "all-point");
  std::printf(
      "for conf_thresh = %.2f: precision = %.2f, recall = %.2f, F1-score = %.2f, TP = %d, FP = %d, "
      "FN = %d, "
      "average IoU = %.2f%%\n",
      options.thresh, e.precision, e.recall, e.f1, e.tp, e.fp, e.fn, 100 * e.average_iou);
  return 0;
}

void add_eval(CLI::App& app, Run& run) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* c = app.add_subcommand(
      "eval", "mAP@0.5, per-class AP, precision, recall, F1 on a dataset's test list");
  add_model_options(*c, o->model, false);
  c->add_option("args", o->args, "MODEL DATASET (or DATASET with --cfg/--weights)")->required();
  c->add_option("--points", o->points, "0: all-point AP (AlexeyAB's default); 11: VOC2007")
      ->capture_default_str();
  c->add_option("--iou", o->iou, "IoU a match needs (strictly above)")->capture_default_str();
  c->add_flag("--quiet", o->quiet, "no progress line");
  add_runtime_options(*c, o->runtime);
  c->callback([o, &run] {
    const size_t need = o->model.cfg.empty() ? 2 : 1;
    if (o->args.size() != need)
      throw CLI::ValidationError(
          "eval", "expected " + std::string(need == 2 ? "MODEL DATASET" : "DATASET"));
    if (need == 2) o->model.model = o->args.front();
    o->dataset = o->args.back();
    run = [o] { return run_eval(*o); };
  });
}

}  // namespace xyolo::apps
