// SWEEP/report.html: one self-contained file, in the style of the retrain report. The trials'
// loss curves overlaid with their verdicts' predicted bands, the leaderboard, and validation mAP
// against latency and against size with the Pareto front marked.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "html.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/train/sweep.h"

namespace fs = std::filesystem;

namespace xyolo::train {

namespace {

const cv::Scalar kWinner(40, 160, 40), kFinalist(200, 120, 30), kPruned(170, 170, 170),
    kAborted(60, 60, 220), kAxis(60, 60, 60);

cv::Scalar colour_of(const TrialResult& r, int winner, int last_rung) {
  if (r.id == winner) return kWinner;
  if (r.status == "aborted" || r.status == "failed") return kAborted;
  return r.rung == last_rung ? kFinalist : kPruned;
}

struct Plot {
  int width = 900, height = 420, left = 70, right = 20, top = 30, bottom = 50;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  cv::Mat image;
  Plot(double x_lo, double x_hi, double y_lo, double y_hi)
      : x0(x_lo), x1(x_hi), y0(y_lo), y1(y_hi) {
    if (!(x1 > x0)) x1 = x0 + 1;
    if (!(y1 > y0)) y1 = y0 + 1;
    image = cv::Mat(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  }
  bool log_y = false;  // y0 > 0: a loss falls over decades, and the ends differ by a few percent
  double fy(double y) const { return log_y ? std::log10(std::max(y, 1e-9)) : y; }
  cv::Point at(double x, double y) const {
    return {left + int((x - x0) / (x1 - x0) * (width - left - right)),
            height - bottom - int((fy(y) - fy(y0)) / (fy(y1) - fy(y0)) * (height - top - bottom))};
  }
  void axes(const std::string& title, const std::string& x_label, const std::string& y_label) {
    cv::rectangle(image, at(x0, y1), at(x1, y0), kAxis, 1);
    for (int k = 0; k <= 4; ++k) {
      const double x = x0 + (x1 - x0) * k / 4,
                   y = log_y ? std::pow(10, fy(y0) + (fy(y1) - fy(y0)) * k / 4)
                             : y0 + (y1 - y0) * k / 4;
      cv::putText(image, fixed(x, x1 - x0 < 10 ? 2 : 0), at(x, y0) + cv::Point(-12, 18),
                  cv::FONT_HERSHEY_SIMPLEX, .4, kAxis, 1, cv::LINE_AA);
      cv::putText(image, fixed(y, y1 - y0 < 10 ? 2 : 0), at(x0, y) + cv::Point(-60, 4),
                  cv::FONT_HERSHEY_SIMPLEX, .4, kAxis, 1, cv::LINE_AA);
    }
    cv::putText(image, title, {left, 20}, cv::FONT_HERSHEY_SIMPLEX, .5, kAxis, 1, cv::LINE_AA);
    cv::putText(image, x_label, {width / 2 - 60, height - 12}, cv::FONT_HERSHEY_SIMPLEX, .45, kAxis,
                1, cv::LINE_AA);
    cv::putText(image, y_label, {4, top - 8}, cv::FONT_HERSHEY_SIMPLEX, .45, kAxis, 1, cv::LINE_AA);
  }
};

// Every trial's average loss over the iterations of the whole plan, and where its latest verdict
// put the final loss (a bar from low to high at the planned end, a tick at the middle).
cv::Mat loss_curves(const fs::path& dir, const SweepResult& result, int last_rung) {
  // A log axis from below the lowest end to a few times the highest end: the first iterations'
  // losses (in the hundreds) are cut off, the ends (a few percent apart) stay apart.
  double low = 1e300, high = 0;
  int planned = 1;
  struct Curve {
    const TrialResult* trial;
    LossRows rows;
    nlohmann::json verdict;
  };
  std::vector<Curve> curves;
  for (const TrialResult& r : result.results) {
    const fs::path folder = dir / "trials" / trial_name(r.id);
    Curve c{&r, read_loss_csv(folder / "loss.csv"), read_json(folder / "verdict.json")};
    if (!c.rows.avg_loss.empty())
      low = std::min(low, c.rows.avg_loss.back()), high = std::max(high, c.rows.avg_loss.back());
    if (!c.verdict.is_null()) planned = std::max(planned, c.verdict.value("planned", 1));
    if (!c.rows.iterations.empty()) planned = std::max(planned, c.rows.iterations.back());
    curves.push_back(std::move(c));
  }
  if (!(high > 0)) low = .1, high = 1;
  Plot plot(0, planned * 1.08, .7 * low, 4 * high);  // room for the bars right of the ends
  plot.log_y = true;
  plot.axes("average loss of every trial (log scale); bars: the verdict's predicted final loss",
            "iteration", "avg loss");
  for (const auto& [r, rows, verdict] : curves) {
    const cv::Scalar colour = colour_of(*r, result.winner, last_rung);
    std::vector<cv::Point> line;
    for (size_t k = 0; k < rows.iterations.size(); ++k)
      line.push_back(plot.at(rows.iterations[k], std::clamp(rows.avg_loss[k], plot.y0, plot.y1)));
    cv::polylines(plot.image, line, false, colour, r->id == result.winner ? 2 : 1, cv::LINE_AA);
    if (verdict.is_null() || !verdict["predicted_final_loss"].is_array()) continue;
    const auto band = verdict["predicted_final_loss"].get<std::vector<double>>();
    const int x = plot.at(verdict.value("planned", planned), 1).x + 6 + 4 * (r->id % 8);
    cv::line(plot.image, {x, plot.at(0, std::min(band[0], plot.y1)).y},
             {x, plot.at(0, std::min(band[2], plot.y1)).y}, colour, 2);
    cv::circle(plot.image, {x, plot.at(0, std::min(band[1], plot.y1)).y}, 3, colour, -1);
  }
  return plot.image;
}

// Validation mAP against `x` (latency or size), the Pareto front joined, trial ids written.
cv::Mat map_against(const SweepResult& result, int last_rung, bool latency) {
  const auto x_of = [&](const TrialResult& r) {
    return latency ? r.latency_ms : r.weights_bytes / 1024;
  };
  double hi = 0, top = 0;
  for (const TrialResult& r : result.results)
    hi = std::max(hi, x_of(r)), top = std::max(top, r.validation_map);
  Plot plot(0, hi * 1.15, 0, std::max(.05, top * 110));
  plot.axes(latency
                ? "validation mAP@0.5 against latency (1 thread, this machine); line: Pareto front"
                : "validation mAP@0.5 against the weights' size",
            latency ? "ms per frame" : "KiB", "mAP %");
  std::vector<const TrialResult*> front;
  for (const TrialResult& r : result.results)
    if (r.pareto) front.push_back(&r);
  std::sort(front.begin(), front.end(), [&](auto* a, auto* b) { return x_of(*a) < x_of(*b); });
  if (latency && front.size() > 1) {
    std::vector<cv::Point> line;
    for (const TrialResult* r : front) line.push_back(plot.at(x_of(*r), 100 * r->validation_map));
    cv::polylines(plot.image, line, false, kWinner, 1, cv::LINE_AA);
  }
  for (const TrialResult& r : result.results) {
    if (x_of(r) <= 0 || r.validation_map < 0) continue;
    const cv::Point p = plot.at(x_of(r), 100 * r.validation_map);
    const cv::Scalar colour = colour_of(r, result.winner, last_rung);
    cv::circle(plot.image, p, r.pareto && latency ? 6 : 4, colour, -1, cv::LINE_AA);
    cv::putText(plot.image, trial_name(r.id), p + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, .38,
                colour, 1, cv::LINE_AA);
  }
  return plot.image;
}

}  // namespace

void write_sweep_report(const SweepOptions& o, const SweepSpace& space, const SweepResult& result) {
  const fs::path dir = fs::absolute(o.out);
  int last_rung = 0;
  for (const TrialResult& r : result.results) last_rung = std::max(last_rung, r.rung);
  std::ostringstream html;
  html << html_head("xyolo sweep");
  html << "<p class=\"deploy\">" << escape(result.message) << "</p>\n";
  html << "<h2>Compute</h2>\n<table><tr><th>trials</th><th>rungs</th><th>keep</th><th>budget a "
          "trial</th><th>training spent</th><th>every trial to its budget</th><th>saved</th></tr>"
       << "<tr><td>" << result.trials.size() << "</td><td>" << space.rungs << "</td><td>"
       << fixed(space.keep, 2) << "</td><td>"
       << (space.iterations > 0 ? std::to_string(space.iterations) + " iterations"
                                : fixed(space.budget_s / 60, 1) + " min")
       << "</td><td>" << fixed(result.seconds_spent / 60, 1) << " min (" << result.iterations_spent
       << " it)</td><td>" << fixed(result.seconds_full / 60, 1) << " min"
       << (result.iterations_full > 0 ? " (" + std::to_string(result.iterations_full) + " it)" : "")
       << "</td><td>" << pct(result.saved()) << "</td></tr></table>\n";
  html << "<h2>Leaderboard</h2>\n<table><tr><th>trial</th>";
  for (const auto& [name, values] : space.parameters) html << "<th>" << escape(name) << "</th>";
  html
      << "<th>rung</th><th>status</th><th>verdict</th><th>validation mAP</th><th>test "
         "mAP</th><th>iterations</th><th>train s</th><th>ms</th><th>KiB</th><th>Pareto</th></tr>\n";
  for (const TrialResult* r : leaderboard_order(result.results)) {
    html << "<tr><td>" << r->id << (r->id == result.winner ? " (winner)" : "") << "</td>";
    for (const auto& [name, value] : result.trials[size_t(r->id)].values)
      html << "<td>" << escape(value) << "</td>";
    html << "<td>" << r->rung + 1 << "</td><td>" << r->status << "</td><td>" << escape(r->verdict)
         << "</td><td>" << (r->validation_map < 0 ? "-" : pct(r->validation_map)) << "</td><td>"
         << (r->test_map < 0 ? "-" : pct(r->test_map)) << "</td><td>" << r->iterations
         << "</td><td>" << fixed(r->seconds, 0) << "</td><td>" << fixed(r->latency_ms, 2)
         << "</td><td>" << fixed(r->weights_bytes / 1024, 0) << "</td><td>"
         << (r->pareto ? "yes" : "") << "</td></tr>\n";
  }
  html << "</table>\n<p>Colours: green the winner, blue the trials that ran the last rung, grey "
          "those pruned at a rung, red those aborted by the verdict or failed.</p>\n";
  html << "<h2>Loss curves</h2>\n"
       << inline_png(loss_curves(dir, result, last_rung), "loss curves")
       << "\n<h2>Accuracy against cost</h2>\n"
       << inline_png(map_against(result, last_rung, true), "mAP against latency")
       << inline_png(map_against(result, last_rung, false), "mAP against size") << "\n";
  html << "<h2>Reproduce</h2>\n<pre>xyolo sweep " << escape(o.dataset) << " --space "
       << escape((dir / "space.yaml").string()) << " -o " << escape(dir.string()) << " --executor "
       << escape(o.executor) << "\n# each trial's command: " << escape((dir / "jobs").string())
       << "/rung-R/NNN.sh</pre>\n</body></html>\n";
  dataset::write_file_atomically((dir / "report.html").string(), html.str());
}

}  // namespace xyolo::train
