// xyolo loss-check LOG: will this run reach an acceptable loss? The verdict from the first part of
// a loss curve (ours or either Darknet's log), against the paper's criteria by default.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "train_options.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/infer/network.h"
#include "xyolo/train/charts.h"
#include "xyolo/train/loss_curve.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct LossCheckOptions {
  std::string log, cfg, criteria, criteria_from, plot;
  double margin = 1.1;
  int planned = 0, burn_in = -1;
  bool json = false;
};

static int run_loss_check(const LossCheckOptions& o) {
  train::LossCurve curve = train::read_loss_curve(o.log);
  // Planned iterations: --planned, else run.json beside the log, else the cfg's max_batches, else
  // 6,000; burn-in likewise, else 1,000.
  int planned = o.planned, burn_in = o.burn_in, first_step = -1;
  const fs::path run_json = fs::path(o.log).parent_path() / "run.json";
  if (fs::exists(run_json)) {
    std::ifstream in(run_json);
    const nlohmann::json run = nlohmann::json::parse(in, nullptr, false);
    if (!run.is_discarded()) {
      if (!planned) planned = run.value("planned_iterations", 0);
      if (burn_in < 0) burn_in = run.value("burn_in", -1);
      const auto steps = run.value("steps", std::vector<int>{});
      if (!steps.empty() && (!o.planned || o.planned == run.value("planned_iterations", 0)))
        first_step = steps[0];
    }
  }
  if (!o.cfg.empty()) {
    const infer::NetOptions net = infer::Network::from_cfg_file(o.cfg).options();
    if (!planned) planned = net.max_batches;
    if (burn_in < 0) burn_in = net.burn_in;
    if (first_step < 0 && net.policy == "steps" && !net.steps.empty() && planned == net.max_batches)
      first_step = net.steps[0];
  }
  if (!planned) planned = 6000;
  if (burn_in < 0) burn_in = 1000;
  if (!o.criteria.empty() && !o.criteria_from.empty())
    throw std::invalid_argument("give --criteria or --criteria-from, not both");
  std::string criteria_source = o.criteria.empty() ? "the paper's" : "--criteria";
  const train::Criteria criteria =
      o.criteria_from.empty() ? parse_criteria(o.criteria)
                              : criteria_from(o.criteria_from, o.margin, burn_in, criteria_source);
  // The first learning-rate step (run.json, else the cfg's for its own max_batches): the
  // prediction models the drop it brings.
  const train::Verdict v =
      train::judge(curve, planned, burn_in, criteria, 0.95, std::max(0, first_step));
  if (!o.plot.empty())
    dataset::write_image_atomically(o.plot,
                                    train::loss_check_chart(curve, v, planned, burn_in, criteria));
  if (o.json) {
    const nlohmann::json out =
        train::verdict_document(v, curve, criteria, criteria_source, planned, burn_in, first_step);
    std::cout << out.dump() << "\n";
  } else {
    std::printf("%s: %s (probability %.2f) after %d of %d iterations\n  %s\n", o.log.c_str(),
                v.verdict.c_str(), v.probability, v.iterations_seen, planned, v.reason.c_str());
    if (v.prediction.sigma > 0)
      std::printf("  predicted final average loss %.3f (95%%: %.3f .. %.3f)\n", v.prediction.mid,
                  v.prediction.low, v.prediction.high);
    // Said with every verdict, a rule's too: the criteria are part of the answer.
    std::printf("  criteria (%s): burn-in < %g, final < %g\n", criteria_source.c_str(),
                criteria.burn_in_loss, criteria.final_loss);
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
  c->add_option(
      "--criteria-from", o->criteria_from,
      "a known-good run (folder or loss.csv): criteria = margin x its average loss at the "
      "end of burn-in and at its end");
  c->add_option("--margin", o->margin, "margin for --criteria-from")->capture_default_str();
  c->add_flag("--json", o->json, "machine-readable output");
  c->add_option("--plot", o->plot, "write the curve, the fitted band and the criteria as a PNG");
  c->callback([o, &run] { run = [o] { return run_loss_check(*o); }; });
}

}  // namespace xyolo::apps
