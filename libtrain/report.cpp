#include "xyolo/train/report.h"

#include <openssl/evp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/stats.h"
#include "xyolo/train/charts.h"

#include "html.h"

namespace fs = std::filesystem;

namespace xyolo::train {

// ---------------------------------------------------------------------------------------------
// Figures

ScoredModel score_model(const std::string& label, const std::string& cfg,
                        const std::string& weights, const std::vector<std::string>& names,
                        const std::string& dataset, const ScoreOptions& options) {
  ScoredModel m;
  m.label = label, m.cfg = cfg, m.weights = weights, m.names = names;
  m.score = score_test_list(cfg, weights, names, dataset, options);
  m.weights_bytes = double(fs::file_size(weights));
  infer::Detector detector(cfg, weights);
  for (const auto& layer : detector.network().layers())
    m.float_ops += layer->float_ops() + layer->binary_ops();  // as the paper counts them
  m.input_width = detector.network().options().width;
  m.input_height = detector.network().options().height;
  // Latency: the first test image, 30 frames after 3 to warm up, one thread; the median.
  cv::Mat bgr = cv::imread(m.score.image_paths.front(), cv::IMREAD_COLOR), rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  std::vector<double> ms;
  for (int k = 0; k < 33; ++k) {
    const auto start = std::chrono::steady_clock::now();
    detector.detect(rgb.data, rgb.cols, rgb.rows, {.25f, options.nms});
    const double elapsed =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (k >= 3) ms.push_back(elapsed);
  }
  std::nth_element(ms.begin(), ms.begin() + long(ms.size() / 2), ms.end());
  m.latency_ms = ms[ms.size() / 2];
  return m;
}

std::vector<ClassThreshold> recommended_thresholds(const infer::Evaluation& evaluation) {
  std::vector<ClassThreshold> out;
  for (const infer::ClassAp& c : evaluation.per_class) {
    const infer::PrPoint p = infer::best_f1_point(c.curve);
    out.push_back({c.name, p, infer::f1_score(p.precision, p.recall)});
  }
  return out;
}

std::string deploy_decision(const ScoredModel& model, const std::optional<ScoredModel>& baseline,
                            double noise) {
  const double mine = model.score.evaluation.map;
  if (!baseline)
    return "deploy the " + model.label + ": test mAP@0.5 " + pct(mine) + " (no baseline given)";
  const double theirs = baseline->score.evaluation.map;
  const ScoredModel& better = mine >= theirs ? model : *baseline;
  const ScoredModel& other = mine >= theirs ? *baseline : model;
  const std::string line = "deploy the " + better.label + ": test mAP@0.5 " +
                           pct(better.score.evaluation.map) + " against " +
                           pct(other.score.evaluation.map) + " for the " + other.label;
  if (std::abs(mine - theirs) <= noise)
    return line + "; the difference is within the noise of " + pct(noise) +
           " (docs/accuracy.md), so either will do";
  return line;
}

// ---------------------------------------------------------------------------------------------
// HTML

namespace {

// Precision against recall per class, with each class's recommended point marked.
cv::Mat pr_chart(const infer::Evaluation& e) {
  const int W = 560, H = 420, left = 60, right = 20, top = 30, bottom = 50;
  cv::Mat chart(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto at = [&](double recall, double precision) {
    return cv::Point(left + int(recall * (W - left - right)),
                     H - bottom - int(precision * (H - top - bottom)));
  };
  for (int k = 0; k <= 10; ++k) {
    const double v = k / 10.0;
    cv::line(chart, at(v, 0), at(v, 1), cv::Scalar(235, 235, 235));
    cv::line(chart, at(0, v), at(1, v), cv::Scalar(235, 235, 235));
    cv::putText(chart, fixed(v, 1), at(v, 0) + cv::Point(-10, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
    cv::putText(chart, fixed(v, 1), at(0, v) + cv::Point(-35, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  }
  cv::putText(chart, "recall", {W / 2 - 20, H - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(chart, "precision", {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  for (size_t k = 0; k < e.per_class.size(); ++k) {
    const infer::ClassAp& c = e.per_class[k];
    const cv::Scalar colour = dataset::class_colour(int(k));
    std::vector<cv::Point> line;
    for (const infer::PrPoint& p : c.curve) line.push_back(at(p.recall, p.precision));
    if (line.size() > 1) cv::polylines(chart, line, false, colour, 2, cv::LINE_AA);
    const infer::PrPoint best = infer::best_f1_point(c.curve);
    if (!c.curve.empty())
      cv::circle(chart, at(best.recall, best.precision), 6, colour, 2, cv::LINE_AA);
    cv::putText(chart, c.name + " AP " + pct(c.ap), {left + 15, H - bottom - 15 - 20 * int(k)},
                cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
  }
  return chart;
}

// One test image's outcome at the recommended thresholds: true positives green, false positives
// red, missed truths yellow.
struct Outcome {
  size_t image = 0;
  int tp = 0, fp = 0, missed = 0;
};

Outcome draw_outcome(const infer::ImageEvaluation& image, const std::vector<ClassThreshold>& at,
                     cv::Mat* canvas) {
  Outcome o;
  std::vector<const infer::Detection*> kept;
  for (const infer::Detection& d : image.detections)
    if (d.cls >= 0 && size_t(d.cls) < at.size() &&
        d.confidence >= at[size_t(d.cls)].point.confidence &&
        at[size_t(d.cls)].point.confidence > 0)
      kept.push_back(&d);
  std::sort(kept.begin(), kept.end(),
            [](auto* a, auto* b) { return a->confidence > b->confidence; });
  std::vector<bool> taken(image.truths.size(), false);
  const int thickness = canvas ? std::max(2, canvas->cols / 300) : 1;
  for (const infer::Detection* d : kept) {
    int match = -1;
    float best = .5f;
    for (size_t j = 0; j < image.truths.size(); ++j) {
      if (taken[j] || image.truths[j].cls != d->cls) continue;
      const float overlap = infer::iou(d->box, image.truths[j].box);
      if (overlap > best) best = overlap, match = int(j);
    }
    if (match >= 0) taken[size_t(match)] = true;
    ++(match >= 0 ? o.tp : o.fp);
    if (canvas)
      cv::rectangle(*canvas, cv::Point(int(d->box.x1), int(d->box.y1)),
                    cv::Point(int(d->box.x2), int(d->box.y2)),
                    match >= 0 ? cv::Scalar(60, 200, 60) : cv::Scalar(40, 40, 230), thickness);
  }
  for (size_t j = 0; j < image.truths.size(); ++j) {
    if (taken[j] || image.truths[j].cls < 0) continue;
    ++o.missed;
    if (canvas)
      cv::rectangle(*canvas, cv::Point(int(image.truths[j].box.x1), int(image.truths[j].box.y1)),
                    cv::Point(int(image.truths[j].box.x2), int(image.truths[j].box.y2)),
                    cv::Scalar(0, 215, 255), thickness);
  }
  return o;
}

cv::Mat detections_sheet(const ScoredModel& m, const std::vector<ClassThreshold>& at,
                         size_t count) {
  std::vector<Outcome> outcomes;
  for (size_t i = 0; i < m.score.images.size(); ++i) {
    Outcome o = draw_outcome(m.score.images[i], at, nullptr);
    o.image = i;
    outcomes.push_back(o);
  }
  std::stable_sort(outcomes.begin(), outcomes.end(), [](const Outcome& a, const Outcome& b) {
    return a.fp + a.missed > b.fp + b.missed;  // the worst first
  });
  outcomes.resize(std::min(outcomes.size(), count));
  std::vector<cv::Mat> pictures;
  std::vector<std::string> captions;
  for (const Outcome& o : outcomes) {
    cv::Mat image = cv::imread(m.score.image_paths[o.image], cv::IMREAD_COLOR);
    if (image.empty()) continue;
    draw_outcome(m.score.images[o.image], at, &image);
    pictures.push_back(image);
    captions.push_back(fs::path(m.score.image_paths[o.image]).filename().string() + ": " +
                       std::to_string(o.tp) + " TP, " + std::to_string(o.fp) + " FP, " +
                       std::to_string(o.missed) + " missed");
  }
  if (pictures.empty()) return {};
  const int cell_w = 300, cell_h = cell_w * pictures[0].rows / std::max(1, pictures[0].cols);
  return dataset::tile_images(pictures, 4, {cell_w, cell_h}, captions);
}

void dataset_section(std::ostream& html, const ReportInputs& in) {
  const fs::path dir = in.dataset_dir;
  const nlohmann::json d = read_json(dir / "dataset.json");
  html << "<h2>Dataset</h2>\n";
  if (d.is_null()) {
    html << "<p>No dataset.json in " << escape(dir.string()) << ".</p>\n";
    return;
  }
  html << "<table><tr><th>split</th><th>images</th><th>negatives</th>";
  const nlohmann::json classes = d.value("classes", nlohmann::json::array());
  for (const auto& c : classes) html << "<th>" << escape(c.get<std::string>()) << " boxes</th>";
  html << "</tr>\n";
  for (const char* split : {"train", "test"}) {
    const nlohmann::json s = d.value(split, nlohmann::json::object());
    html << "<tr><td>" << split << "</td><td>" << s.value("images", 0) << "</td><td>"
         << s.value("negatives", 0) << "</td>";
    for (const auto& b : s.value("boxes", nlohmann::json::array())) html << "<td>" << b << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n<h3>The split's "
          "groups</h3>\n<table><tr><th>group</th><th>images</th><th>side</th></tr>\n";
  for (const auto& g : d["split"].value("groups", nlohmann::json::array()))
    html << "<tr><td>" << escape(g.value("name", "")) << "</td><td>" << g.value("images", 0)
         << "</td><td>" << escape(g.value("side", "")) << "</td></tr>\n";
  html << "</table>\n";
  try {
    dataset::ReadOptions read;
    read.darknet_lists = {"train", "valid"};
    const dataset::Export all = dataset::read_darknet(dir.string(), read);
    std::vector<std::string> names;
    for (const auto& c : classes) names.push_back(c.get<std::string>());
    html << "<h3>Box sizes and places</h3>\n"
         << inline_png(dataset::stats_chart(dataset::compute_stats(all, names)),
                       "dataset statistics")
         << "\n";
  } catch (const std::exception& e) {
    html << "<p>Statistics unavailable: " << escape(e.what()) << "</p>\n";
  }
  const nlohmann::json v = read_json(dir / "validation.json");
  const nlohmann::json problems = v.value("problems", nlohmann::json::array());
  html << "<h3>Validation</h3>\n<p>" << v.value("errors", 0) << " errors, "
       << v.value("warnings", 0) << " warnings.</p>\n";
  if (!problems.empty()) {
    html << "<table><tr><th>severity</th><th>where</th><th>problem</th></tr>\n";
    size_t shown = 0;
    for (const auto& p : problems) {
      if (++shown > 100) break;
      html << "<tr><td>" << escape(p.value("severity", "")) << "</td><td>"
           << escape(p.value("file", "") + ":" + std::to_string(p.value("line", 0))) << "</td><td>"
           << escape(p.value("message", "")) << "</td></tr>\n";
    }
    html << "</table>\n";
    if (problems.size() > 100)
      html << "<p>" << problems.size() - 100 << " more in validation.json.</p>\n";
  }
}

void training_section(std::ostream& html, const ReportInputs& in) {
  if (in.train_dir.empty()) return;
  const fs::path dir = in.train_dir;
  html << "<h2>Training</h2>\n";
  const nlohmann::json run = read_json(dir / "run.json");
  const LossRows rows = read_loss_csv(dir / "loss.csv");
  if (!rows.iterations.empty()) {
    const int planned = run.value("planned_iterations", rows.iterations.back());
    html << inline_png(training_chart(rows.iterations, rows.loss, rows.avg_loss, rows.maps, planned,
                                      "loss and validation mAP@0.5"),
                       "training chart")
         << "\n<p>" << rows.iterations.back() << " of " << planned
         << " planned iterations; final average loss " << fixed(rows.avg_loss.back(), 3)
         << ".</p>\n";
  }
  const nlohmann::json verdict = read_json(dir / "verdict.json");
  if (!verdict.is_null()) {
    html << "<h3>Early-abort verdict</h3>\n<p>At iteration " << verdict.value("iterations_seen", 0)
         << ": <b>" << escape(verdict.value("verdict", "")) << "</b> with probability "
         << pct(verdict.value("probability", 0.0));
    if (verdict.contains("reason")) html << ": " << escape(verdict.value("reason", ""));
    if (verdict.contains("criteria"))
      html << " (criteria: burn-in " << fixed(verdict["criteria"].value("burn_in", 0.0), 3)
           << ", final " << fixed(verdict["criteria"].value("final", 0.0), 3) << ", from "
           << escape(verdict["criteria"].value("source", "")) << ").";
    if (run.contains("early_abort") && run["early_abort"].value("stops", true))
      html << " The run stops on an abort verdict (--early-abort) and keeps its best weights.";
    else
      html << " It is shown, not acted on: only --early-abort stops a run.";
    html << "</p>\n";
  }
  if (verdict.is_null())
    html << "<h3>Early-abort verdict</h3>\n<p>None: the run ended within its burn-in of "
         << run.value("burn_in", 0) << " iterations, where the loss says nothing yet.</p>\n";
  if (fs::exists(dir / "loss-check.png"))
    html << inline_png(cv::imread((dir / "loss-check.png").string()), "early-abort band") << "\n";
}

void results_section(std::ostream& html, const ReportInputs& in) {
  const ScoredModel& m = in.model;
  const std::vector<ClassThreshold> at = recommended_thresholds(m.score.evaluation);
  html << "<h2>Test results</h2>\n<p>" << m.score.images.size()
       << " test images. The thresholds are each class's best F1 on this test split.</p>\n"
       << "<table><tr><th>class</th><th>truths</th><th>AP@0.5</th>";
  if (in.baseline) html << "<th>" << escape(in.baseline->label) << " AP@0.5</th>";
  html << "<th>threshold</th><th>precision</th><th>recall</th><th>F1</th></tr>\n";
  for (size_t k = 0; k < at.size(); ++k) {
    const infer::ClassAp& c = m.score.evaluation.per_class[k];
    html << "<tr><td>" << escape(c.name) << "</td><td>" << c.truths << "</td><td>" << pct(c.ap)
         << "</td>";
    if (in.baseline) {
      const auto& theirs = in.baseline->score.evaluation.per_class;
      html << "<td>" << (k < theirs.size() ? pct(theirs[k].ap) : "") << "</td>";
    }
    html << "<td>" << fixed(at[k].point.confidence, 3) << "</td><td>"
         << fixed(at[k].point.precision, 2) << "</td><td>" << fixed(at[k].point.recall, 2)
         << "</td><td>" << fixed(at[k].f1, 2) << "</td></tr>\n";
  }
  html << "<tr><td><b>mAP@0.5</b></td><td></td><td><b>" << pct(m.score.evaluation.map)
       << "</b></td>";
  if (in.baseline) html << "<td><b>" << pct(in.baseline->score.evaluation.map) << "</b></td>";
  html << "<td></td><td></td><td></td><td></td></tr></table>\n"
       << "<h3>Precision and recall</h3>\n"
       << inline_png(pr_chart(m.score.evaluation), "precision-recall curves") << "\n"
       << "<h3>Detections, the worst images first</h3>\n"
       << "<p><span style=\"color:#3c3\">green</span>: true positives; "
          "<span style=\"color:#e33\">red</span>: false positives; "
          "<span style=\"color:#db0\">yellow</span>: missed truths.</p>\n"
       << inline_png(detections_sheet(m, at, 12), "detections on test images") << "\n";
}

void model_section(std::ostream& html, const ReportInputs& in) {
  // The paper's xYOLO does 0.039 BFLOPs at 9.66 FPS on a Raspberry Pi 3 B: about 0.38 GFLOP/s
  // on that network. The robot's estimate scales it by FLOPs, a rough guide only.
  constexpr double kPiFlopsPerSecond = 0.039e9 * 9.66;
  html << "<h2>Model</h2>\n<table><tr><th></th><th>input</th><th>weights</th><th>BFLOPs</th>"
          "<th>latency here</th><th>FPS here</th><th>robot FPS (estimate)</th></tr>\n";
  std::vector<const ScoredModel*> models = {&in.model};
  if (in.baseline) models.push_back(&*in.baseline);
  for (const ScoredModel* m : models)
    html << "<tr><td>" << escape(m->label) << "</td><td>" << m->input_width << "x"
         << m->input_height << "</td><td>" << fixed(m->weights_bytes / 1e6, 2) << " MB</td><td>"
         << fixed(m->float_ops / 1e9, 3) << "</td><td>" << fixed(m->latency_ms, 2) << " ms</td><td>"
         << fixed(1000 / std::max(1e-6, m->latency_ms), 0) << "</td><td>"
         << fixed(kPiFlopsPerSecond / std::max(1.0, m->float_ops), 1) << "</td></tr>\n";
  html << "</table>\n<p>Latency: the median of 30 frames on one thread of this machine, frame to "
          "boxes. The robot's estimate scales the paper's 9.66 FPS for 0.039 BFLOPs on a Raspberry "
          "Pi 3 B by the model's FLOPs.</p>\n";
}

}  // namespace

void write_report(const ReportInputs& in, const std::string& path) {
  std::ostringstream html;
  html << html_head(in.title);
  html << "<p class=\"deploy\">" << escape(in.deploy_line) << "</p>\n";
  if (!in.stage_seconds.empty()) {
    html << "<table><tr>";
    double total = 0;
    for (const auto& [stage, seconds] : in.stage_seconds)
      html << "<th>" << escape(stage) << "</th>", total += seconds;
    html << "<th>total</th></tr><tr>";
    for (const auto& [stage, seconds] : in.stage_seconds)
      html << "<td>" << fixed(seconds, 1) << " s</td>";
    html << "<td>" << fixed(total, 1) << " s</td></tr></table>\n";
  }
  dataset_section(html, in);
  if (!in.augment_preview_png.empty() && fs::exists(in.augment_preview_png))
    html << "<h2>Augmentation</h2>\n"
         << inline_png(cv::imread(in.augment_preview_png), "augmentation preview") << "\n";
  training_section(html, in);
  results_section(html, in);
  model_section(html, in);
  if (!in.commands.empty()) {
    html << "<h2>Reproduce</h2>\n<pre>";
    for (const std::string& c : in.commands) html << escape(c) << "\n";
    html << "</pre>\n";
  }
  html << "</body></html>\n";
  dataset::write_file_atomically(path, html.str());
}

}  // namespace xyolo::train
