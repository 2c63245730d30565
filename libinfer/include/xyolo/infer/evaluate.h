// mAP@0.5 and the thresholded metrics as AlexeyAB's `detector map` computes and prints them.
#pragma once

#include <string>
#include <vector>

#include "xyolo/infer/detector.h"

namespace xyolo::infer {

struct Truth {
  int cls = 0;
  Box box;
};

// One image: its detections (after NMS, every class entry above 0.005, in the order the detector
// produced them) and its truths, in the same pixel coordinates.
struct ImageEvaluation {
  std::vector<Detection> detections;
  std::vector<Truth> truths;
};

struct EvaluationOptions {
  float iou_threshold = .5f;  // a match needs IoU strictly above this
  int points = 0;       // 0: all-point interpolation (AlexeyAB's default); 11: VOC2007; 101: COCO
  float thresh = .25f;  // confidence for precision, recall, F1 and average IoU
};

// One point of a precision-recall curve: counting every detection of the class at or above
// `confidence`.
struct PrPoint {
  float confidence = 0;
  double precision = 0, recall = 0;
};

struct ClassAp {
  std::string name;
  double ap = 0;
  int truths = 0;
  int tp = 0, fp = 0;          // at `thresh`
  std::vector<PrPoint> curve;  // at each of the class's ranked detections, confidence falling
};

// 2PR / (P + R), 0 when both are 0.
double f1_score(double precision, double recall);

// The point of the curve with the best F1: the confidence threshold to recommend for the class
// (a zero point when the curve is empty).
PrPoint best_f1_point(const std::vector<PrPoint>& curve);

struct Evaluation {
  double map = 0;  // mean over classes of AP
  std::vector<ClassAp> per_class;
  double precision = 0, recall = 0, f1 = 0, average_iou = 0;  // at `thresh`
  int tp = 0, fp = 0, fn = 0;
};

// AlexeyAB's rules: a detection is matched to the truth of its class with the highest IoU above the
// threshold; ranked by confidence, it is a TP when that truth is not yet taken by a higher-ranked
// detection, else FP (no fallback to another truth). AP: all-point area under the precision
// envelope, or the mean of `points` interpolated precisions. At `thresh`, a detection is TP when
// matched and no earlier detection of the same image (in detector order, any confidence) took that
// truth. `names` gives the class count.
Evaluation evaluate(const std::vector<ImageEvaluation>& images,
                    const std::vector<std::string>& names, const EvaluationOptions& options = {});

}  // namespace xyolo::infer
