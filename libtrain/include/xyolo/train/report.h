// The report a team reads at the venue (issue 15): one self-contained HTML file, with every image
// inline, that opens from a USB stick without a network. It is built from the files that a
// conversion and a training run leave behind, plus the model scored on the dataset's test list,
// so `xyolo report RUN` can rebuild it at any time.
//
//   ReportInputs in;
//   in.dataset_dir = "RUN/dataset", in.train_dir = "RUN/train";
//   in.model = score_model("new model", "RUN/model/model.cfg", "RUN/model/model.weights", names,
//                          in.dataset_dir, {});
//   write_report(in, "RUN/report.html");
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "xyolo/train/scoring.h"

namespace xyolo::train {

// A model as the report shows it: its test figures, size and speed.
struct ScoredModel {
  std::string label;  // "new model", "baseline"
  std::string cfg, weights;
  std::vector<std::string> names;
  TestScore score;
  double weights_bytes = 0;
  double float_ops = 0;   // per frame, Darknet's count (2 x multiply-adds, XNOR included)
  double latency_ms = 0;  // median over repeated frames on this machine, one thread
  int input_width = 0, input_height = 0;
};

// Scores the model on DATASET's test list and times it on the list's first image.
ScoredModel score_model(const std::string& label, const std::string& cfg,
                        const std::string& weights, const std::vector<std::string>& names,
                        const std::string& dataset, const ScoreOptions& options);

// The per-class confidence threshold to recommend: the best F1 of the class's PR curve.
struct ClassThreshold {
  std::string name;
  infer::PrPoint point;
  double f1 = 0;
};
std::vector<ClassThreshold> recommended_thresholds(const infer::Evaluation& evaluation);

// Which model to deploy, in one line: the better test mAP, and whether the difference is within
// `noise` (mAP points, as a fraction) and so not a reason to change.
std::string deploy_decision(const ScoredModel& model, const std::optional<ScoredModel>& baseline,
                            double noise);

struct ReportInputs {
  std::string title = "xyolo retrain";
  std::string dataset_dir;  // a converted dataset: dataset.json, validation.json, obj.data
  std::string train_dir;    // a training run: loss.csv, run.json (empty: no training section)
  ScoredModel model;
  std::optional<ScoredModel> baseline;
  std::string deploy_line;
  std::vector<std::pair<std::string, double>> stage_seconds;  // what took how long
  std::vector<std::string> commands;                          // to reproduce the run
  std::string augment_preview_png;                            // a PNG file to show, or empty
};

// Writes the report under a temporary name and renames it. Throws std::runtime_error.
void write_report(const ReportInputs& inputs, const std::string& path);

}  // namespace xyolo::train
