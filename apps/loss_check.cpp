// xyolo loss-check LOG: will this run reach an acceptable loss? The verdict from the first part of
// a loss curve (ours or either Darknet's log), against the paper's criteria by default.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "xyolo/infer/network.h"
#include "xyolo/train/loss_curve.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct LossCheckOptions {
  std::string log, cfg, criteria;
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
  c->callback([o, &run] { run = [o] { return run_loss_check(*o); }; });
}

}  // namespace xyolo::apps
