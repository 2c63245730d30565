#include "xyolo/train/charts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace xyolo::train {
namespace {

// An iteration count under the x axis, centred on its tick at x; the last one kept inside.
void put_iteration_label(cv::Mat& image, int iteration, int x) {
  const std::string label = std::to_string(iteration);
  const int width = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, nullptr).width;
  x = std::min(x - width / 2, image.cols - width - 2);
  cv::putText(image, label, {x, image.rows - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0), 1);
}

}  // namespace

cv::Mat training_chart(const std::vector<int>& iterations, const std::vector<double>& loss,
                       const std::vector<double>& avg_loss,
                       const std::vector<std::pair<int, double>>& maps, int planned,
                       const std::string& title) {
  const int W = 900, H = 500, left = 60, right = 60, top = 40, bottom = 40;
  cv::Mat image(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  planned = std::max({planned, iterations.empty() ? 1 : iterations.back(), 1});
  // The axis follows the average loss (the raw loss' first iterations are in the hundreds).
  double y_max = 1;
  for (size_t i = avg_loss.size() / 20; i < avg_loss.size(); ++i)
    if (std::isfinite(avg_loss[i])) y_max = std::max(y_max, avg_loss[i]);
  y_max *= 1.2;
  const auto px = [&](double t, double y) {
    return cv::Point(left + int((W - left - right) * t / planned),
                     top + int((H - top - bottom) * (1 - std::clamp(y, 0.0, 1.0))));
  };
  cv::rectangle(image, {left, top}, {W - right, H - bottom}, cv::Scalar(0, 0, 0), 1);
  std::vector<cv::Point> raw, avg;
  for (size_t i = 0; i < iterations.size(); ++i) {
    if (std::isfinite(loss[i])) raw.push_back(px(iterations[i], loss[i] / y_max));
    if (std::isfinite(avg_loss[i])) avg.push_back(px(iterations[i], avg_loss[i] / y_max));
  }
  cv::polylines(image, raw, false, cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
  cv::polylines(image, avg, false, cv::Scalar(200, 100, 0), 2, cv::LINE_AA);
  std::vector<cv::Point> map_points;
  for (const auto& [t, m] : maps) {
    map_points.push_back(px(t, m));
    cv::circle(image, map_points.back(), 3, cv::Scalar(0, 0, 220), cv::FILLED, cv::LINE_AA);
    cv::putText(image, cv::format("%.0f%%", 100 * m), map_points.back() + cv::Point(4, -6),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  }
  cv::polylines(image, map_points, false, cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  cv::putText(image, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  for (int k = 0; k <= 4; ++k) {
    const double y = double(k) / 4;
    cv::putText(image, cv::format("%.1f", y * y_max), {8, px(0, y).y + 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar(200, 100, 0), 1);
    cv::putText(image, cv::format("%d%%", 25 * k), {W - right + 6, px(0, y).y + 4},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 220), 1);
    const int t = planned * k / 4;
    put_iteration_label(image, t, px(t, 0).x);
  }
  cv::putText(image, "avg loss", {left + 8, top + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(200, 100, 0), 1, cv::LINE_AA);
  cv::putText(image, "validation mAP@0.5", {left + 8, top + 36}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  cv::putText(image, "iteration", {W / 2 - 30, H - 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0), 1);
  return image;
}

cv::Mat loss_check_chart(const LossCurve& curve, const Verdict& v, int planned, int burn_in,
                         const Criteria& criteria) {
  const int W = 900, H = 500, left = 60, right = 20, top = 40, bottom = 40;
  cv::Mat image(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  // Scaled to the criteria and the curve after burn-in, the part the verdict reads; the start of
  // burn-in (tens, falling fast) runs off the top.
  double y_max = std::max(criteria.burn_in_loss * 1.25, criteria.final_loss * 1.5);
  for (size_t i = 0; i < curve.avg_loss.size(); ++i)
    if (curve.iteration[i] >= burn_in && std::isfinite(curve.avg_loss[i]))
      y_max = std::max(y_max, std::min(curve.avg_loss[i] * 1.1, 3 * criteria.burn_in_loss));
  const auto px = [&](double t, double y) {
    return cv::Point(left + int((W - left - right) * t / planned),
                     top + int((H - top - bottom) * (1 - std::clamp(y / y_max, 0.0, 1.0))));
  };
  cv::rectangle(image, {left, top}, {W - right, H - bottom}, cv::Scalar(0, 0, 0), 1);
  if (!v.prediction.band.empty()) {
    std::vector<cv::Point> band;
    for (const auto& b : v.prediction.band) band.push_back(px(b[0], b[3]));
    for (auto it = v.prediction.band.rbegin(); it != v.prediction.band.rend(); ++it)
      band.push_back(px((*it)[0], (*it)[2]));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{band}, cv::Scalar(250, 220, 190));
    std::vector<cv::Point> mid;
    for (const auto& b : v.prediction.band) mid.push_back(px(b[0], b[1]));
    cv::polylines(image, mid, false, cv::Scalar(200, 100, 0), 2, cv::LINE_AA);
  }
  std::vector<cv::Point> observed;
  for (size_t i = 0; i < curve.iteration.size(); ++i)
    if (std::isfinite(curve.avg_loss[i]))
      observed.push_back(px(curve.iteration[i], curve.avg_loss[i]));
  cv::polylines(image, observed, false, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  cv::line(image, px(0, criteria.final_loss), px(planned, criteria.final_loss),
           cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  cv::line(image, px(burn_in, 0), px(burn_in, y_max), cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
  cv::line(image, px(0, criteria.burn_in_loss), px(burn_in, criteria.burn_in_loss),
           cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
  char title[256];
  std::snprintf(title, sizeof title,
                "%s (p %.2f): predicted final avg loss %.2f [%.2f, %.2f] at %d; final < %g (red), "
                "burn-in < %g (orange)",
                v.verdict.c_str(), v.probability, v.prediction.mid, v.prediction.low,
                v.prediction.high, planned, criteria.final_loss, criteria.burn_in_loss);
  cv::putText(image, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  for (int k = 0; k <= 4; ++k) {
    const double y = y_max * k / 4;
    cv::putText(image, cv::format("%.1f", y), {8, px(0, y).y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1);
    const int t = planned * k / 4;
    put_iteration_label(image, t, px(t, 0).x);
  }
  return image;
}

}  // namespace xyolo::train
