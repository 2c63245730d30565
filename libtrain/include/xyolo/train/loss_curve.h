// Loss curves and the early-abort verdict: read a training log (ours or either Darknet's), fit
// learning-curve families to the average loss after burn-in with Ceres, and predict the final
// average loss with an interval.
#pragma once

#include <array>
#include <cmath>
#include <iosfwd>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

namespace xyolo::train {

struct LossCurve {
  std::vector<int> iteration;
  std::vector<double> loss, avg_loss;  // avg: Darknet's running average (0.9 old + 0.1 new)
  std::vector<int> unreadable_lines;   // lines that looked like iterations but did not parse
  // The second signal, where the run has one: (iteration, validation mAP@0.5), loss.csv's map50.
  std::vector<std::pair<int, double>> validation_map;
  int planned = 0, burn_in = 0;  // from run.json beside loss.csv, else 0
  std::string format;            // "xyolo", "darknet" or "alexeyab"
};

// loss.csv (header iteration,images,loss,avg_loss,...), the original Darknet's output
// ("12: 6.92, 69.68 avg, 0.001000 rate, 1.84 seconds, 768 images") or AlexeyAB's
// ("1000: 5.23, 5.40 avg loss, 0.001 rate, 2.3 seconds, 64000 images, 1.2 hours left"); other
// lines are skipped. Throws std::runtime_error naming the file when nothing is read. The file is
// streamed: a log of any size is read line by line.
LossCurve read_loss_curve(const std::string& path);
LossCurve parse_loss_curve(std::istream& lines, const std::string& name);
LossCurve parse_loss_curve(const std::string& text, const std::string& name);

struct Criteria {
  double burn_in_loss = 6;  // average loss at the end of burn-in must be below this
  double final_loss = 1.5;  // predicted final average loss must be below this
};

// Criteria from a known-good run (its loss.csv, or any log read_loss_curve reads): margin x its
// average loss at the end of burn-in (the last iteration <= burn_in) and margin x its final average
// loss. Throws std::runtime_error when the run's curve does not reach burn_in.
Criteria criteria_from_run(const LossCurve& good_run, int burn_in, double margin = 1.1);

struct Prediction {
  // The heaviest family: "pow3" (c + a t^-alpha), "exp3" (c + a exp(-b t)) or "log-power"
  // (a / (1 + (t / e^b)^alpha)), t counting iterations at the full learning rate.
  std::string family;
  double low = 0, mid = 0, high = 0;  // 95% interval of the average loss at the planned iteration
  double sigma = 0;                   // the prediction's standard deviation
  // The combined fit from the first fitted iteration to the planned one (for plots): t, mid, low,
  // high.
  std::vector<std::array<double, 4>> band;
};

// Fits the three families to avg_loss for iterations >= start, the end of burn-in (robust Cauchy
// loss; at most 400 evenly spaced points; t counted from where the burn-in's accumulated learning
// rate puts it, start - 0.8 start for Darknet's ramp) and combines their predictions weighted by
// the inverse of how well each, fitted to the first four fifths, predicts the last fifth; the
// interval holds each family's parameter covariance (Ceres), the residuals' robust spread and the
// families' disagreement, scaled by a factor calibrated on our own runs (loss_curve.cpp). With a
// learning-rate step ahead (first_step after the last point and before `planned`), the families
// predict the loss at the step and a drop measured on our own runs (x0.91, sd 0.043) takes it to
// the end. Throws std::invalid_argument with fewer than 10 points.
Prediction predict_final_loss(const LossCurve& curve, int planned, int start, int first_step = 0);

struct Verdict {
  std::string verdict;     // "continue", "abort" or "uncertain"
  double probability = 0;  // of the verdict's outcome (success for continue, failure for abort)
  double loss_at_burn_in_end = NAN;  // NaN until the curve has reached the end of burn-in
  Prediction prediction;
  int iterations_seen = 0;
  std::string reason;
};

// The paper's rule by default: abort when the average loss at the end of burn-in is not below
// criteria.burn_in_loss, or NaN/divergence; else continue (abort) when the predicted final average
// loss is below (above) criteria.final_loss with probability >= confidence; else uncertain.
// The validation mAP overrides a loss verdict that is not an abort: at least two evaluations after
// burn-in, all below 0.1%, at a third of the plan or later, abort (the loss cannot tell a detector
// that finds nothing). No verdict during burn-in. first_step: the schedule's first learning-rate
// step (0: none).
Verdict judge(const LossCurve& curve, int planned, int burn_in, const Criteria& criteria,
              double confidence = 0.95, int first_step = 0);

// The verdict as a document (schemas/verdict.schema.json): what `xyolo loss-check --json` prints
// and `xyolo train --early-abort` writes to RUN/verdict.json. loss_at_burn_in_end is null until it
// was measured (in burn-in, or a divergence decided first), predicted_final_loss null when no
// prediction was made (a rule decided, or too few points); criteria_source says where the criteria
// came from ("the paper's", "--criteria",
// "--criteria-from RUN").
nlohmann::json verdict_document(const Verdict& verdict, const LossCurve& curve,
                                const Criteria& criteria, const std::string& criteria_source,
                                int planned, int burn_in, int first_step);

}  // namespace xyolo::train
