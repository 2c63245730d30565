// Pictures of training for people: the run's loss and mAP over iterations (like Darknet's
// chart.png) and the early-abort verdict's fitted band.
#pragma once

#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/train/loss_curve.h"

namespace xyolo::train {

// Loss (grey) and average loss (blue) per iteration on the left axis, validation mAP@0.5 (red
// points, 0-100%) on the right, over 0..planned iterations, with a title line.
cv::Mat training_chart(const std::vector<int>& iterations, const std::vector<double>& loss,
                       const std::vector<double>& avg_loss,
                       const std::vector<std::pair<int, double>>& maps, int planned,
                       const std::string& title);

// The observed average loss, the fitted band to the planned iteration and the criteria.
cv::Mat loss_check_chart(const LossCurve& curve, const Verdict& verdict, int planned, int burn_in,
                         const Criteria& criteria);

}  // namespace xyolo::train
