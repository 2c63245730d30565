// xyolo eval MODEL DATASET: mAP@0.5 and P/R/F1/IoU at --thresh on the dataset's test list, with
// AlexeyAB's `detector map` rules (detections above 0.005 after NMS).
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "model_files.h"
#include "runtime_options.h"
#include "xyolo/infer/evaluate.h"
#include "xyolo/train/scoring.h"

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
  const std::vector<std::string> names =
      class_names(files, infer::Detector(files.cfg, files.weights).classes());
  train::ScoreOptions score;
  score.threads = o.runtime.threads;
  score.nms = o.runtime.nms >= 0 ? o.runtime.nms : files.thresholds.nms;
  score.progress = o.quiet ? nullptr : &std::cerr;
  infer::EvaluationOptions& options = score.evaluation;
  options.points = o.points;
  options.iou_threshold = o.iou;
  options.thresh = o.runtime.thresh >= 0 ? o.runtime.thresh : files.thresholds.confidence;
  const train::TestScore scored =
      train::score_test_list(files.cfg, files.weights, names, o.dataset, score);
  const infer::Evaluation& e = scored.evaluation;
  const auto& images = scored.images;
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
  add_runtime_options(*c, o->runtime, false);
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
