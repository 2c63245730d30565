// xyolo loss-check LOG: will this run reach an acceptable loss? The verdict from the first part of
// a loss curve (ours or either Darknet's log), against the paper's criteria by default.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/infer/network.h"
#include "xyolo/train/loss_curve.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct LossCheckOptions {
  std::string log, cfg, criteria, plot;
  int planned = 0, burn_in = -1;
  bool json = false;
};

static train::Criteria parse_criteria(const std::string& text) {
  train::Criteria c;
  for (const std::string& item : CLI::detail::split(text, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    double value = 0;
    try {
      value = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      throw std::invalid_argument("--criteria " + item + ": expected burn-in=L1,final=L2");
    }
    if (eq == std::string::npos || (key != "burn-in" && key != "final"))
      throw std::invalid_argument("--criteria " + item + ": expected burn-in=L1,final=L2");
    (key == "burn-in" ? c.burn_in_loss : c.final_loss) = value;
  }
  return c;
}

// The observed average loss, the fitted band to the planned iteration and the criteria, as a PNG.
static void plot(const std::string& path, const train::LossCurve& curve, const train::Verdict& v,
                 int planned, int burn_in, const train::Criteria& criteria) {
  const int W = 900, H = 500, left = 60, right = 20, top = 40, bottom = 40;
  cv::Mat image(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double y_max = std::max(criteria.burn_in_loss, criteria.final_loss) * 1.5;
  for (double y : curve.avg_loss)
    if (std::isfinite(y)) y_max = std::max(y_max, std::min(y, 3 * criteria.burn_in_loss));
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
    cv::putText(image, std::to_string(t), {px(t, 0).x - 10, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1);
  }
  dataset::write_image_atomically(path, image);
}

static int run_loss_check(const LossCheckOptions& o) {
  train::LossCurve curve = train::read_loss_curve(o.log);
  // Planned iterations: --planned, else run.json beside the log, else the cfg's max_batches, else
  // 6,000; burn-in likewise, else 1,000.
  int planned = o.planned, burn_in = o.burn_in;
  const fs::path run_json = fs::path(o.log).parent_path() / "run.json";
  if (fs::exists(run_json)) {
    std::ifstream in(run_json);
    const nlohmann::json run = nlohmann::json::parse(in, nullptr, false);
    if (!run.is_discarded()) {
      if (!planned) planned = run.value("planned_iterations", 0);
      if (burn_in < 0) burn_in = run.value("burn_in", -1);
    }
  }
  if (!o.cfg.empty()) {
    const infer::NetOptions net = infer::Network::from_cfg_file(o.cfg).options();
    if (!planned) planned = net.max_batches;
    if (burn_in < 0) burn_in = net.burn_in;
  }
  if (!planned) planned = 6000;
  if (burn_in < 0) burn_in = 1000;
  const train::Criteria criteria = parse_criteria(o.criteria);
  const train::Verdict v = train::judge(curve, planned, burn_in, criteria);
  if (!o.plot.empty()) plot(o.plot, curve, v, planned, burn_in, criteria);
  if (o.json) {
    nlohmann::json out = {
        {"verdict", v.verdict},
        {"probability", v.probability},
        {"loss_at_burn_in_end", v.loss_at_burn_in_end},
        {"predicted_final_loss", {v.prediction.low, v.prediction.mid, v.prediction.high}},
        {"iterations_seen", v.iterations_seen},
        {"criteria", {{"burn_in", criteria.burn_in_loss}, {"final", criteria.final_loss}}},
        {"planned", planned},
        {"burn_in", burn_in},
        {"reason", v.reason},
        {"unreadable_lines", curve.unreadable_lines}};
    std::cout << out.dump() << "\n";
  } else {
    std::printf("%s: %s (probability %.2f) after %d of %d iterations\n  %s\n", o.log.c_str(),
                v.verdict.c_str(), v.probability, v.iterations_seen, planned, v.reason.c_str());
    if (v.prediction.sigma > 0)
      std::printf(
          "  predicted final average loss %.3f (95%%: %.3f .. %.3f); criteria: burn-in < %g, final "
          "< %g\n",
          v.prediction.mid, v.prediction.low, v.prediction.high, criteria.burn_in_loss,
          criteria.final_loss);
    if (!curve.unreadable_lines.empty())
      std::printf("  %zu line(s) looked like iterations but did not parse (first: line %d)\n",
                  curve.unreadable_lines.size(), curve.unreadable_lines.front());
  }
  return 0;
}

void add_loss_check(CLI::App& app, Run& run) {
  auto o = std::make_shared<LossCheckOptions>();
  CLI::App* c = app.add_subcommand(
      "loss-check", "judge from the start of a loss curve whether the run will succeed");
  c->add_option("log", o->log, "loss.csv or a Darknet training log")->required();
  c->add_option("--planned", o->planned,
                "planned iterations (default: run.json, else --cfg's max_batches, else 6000)");
  c->add_option("--burn-in", o->burn_in,
                "burn-in iterations (default: run.json, else --cfg, else 1000)");
  c->add_option("--cfg", o->cfg, "the run's Darknet cfg (max_batches, burn_in)");
  c->add_option("--criteria", o->criteria,
                "burn-in=L1,final=L2 (default burn-in=6,final=1.5, the paper's)");
  c->add_flag("--json", o->json, "machine-readable output");
  c->add_option("--plot", o->plot, "write the curve, the fitted band and the criteria as a PNG");
  c->callback([o, &run] { run = [o] { return run_loss_check(*o); }; });
}

}  // namespace xyolo::apps
