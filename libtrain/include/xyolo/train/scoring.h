// A model scored on a Darknet dataset's test list, as `xyolo eval` scores it (AlexeyAB's
// `detector map` rules, detections above 0.005 after NMS): the figures, and each image's
// detections and truths for pictures.
//
//   const TestScore score = score_test_list(cfg, weights, names, "dataset", {});
//   score.evaluation.map  // mAP@0.5
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "xyolo/infer/evaluate.h"

namespace xyolo::train {

struct ScoreOptions {
  int threads = 1;
  float nms = .45f;
  infer::EvaluationOptions evaluation;  // IoU, AP points, the threshold of P/R/F1
  std::ostream* progress = nullptr;
};

struct TestScore {
  std::vector<std::string> image_paths;        // per test image
  std::vector<infer::ImageEvaluation> images;  // detections and truths, in pixels
  infer::Evaluation evaluation;
};

// Reads DATASET's test list (valid= in obj.data). Truths of types not in `names` count for no
// class. Throws InputError for a bad dataset and std::runtime_error for an unreadable image or
// an empty list.
TestScore score_test_list(const std::string& cfg, const std::string& weights,
                          const std::vector<std::string>& names, const std::string& dataset,
                          const ScoreOptions& options);

}  // namespace xyolo::train
