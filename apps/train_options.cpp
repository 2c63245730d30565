#include "train_options.h"

#include <time.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <tuple>

#include "dataset_options.h"
#include "model_files.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/train/family.h"
#include "xyolo/train/xyolo_cfg.h"

#include <filesystem>
#include <fstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace xyolo::apps {

train::Criteria parse_criteria(const std::string& text) {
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

train::Criteria criteria_from(const std::string& run, double margin, int default_burn_in,
                              std::string& source) {
  const fs::path dir(run);
  const fs::path log = fs::is_directory(dir) ? dir / "loss.csv" : dir;
  int burn_in = default_burn_in;
  const fs::path run_json = log.parent_path() / "run.json";
  if (fs::exists(run_json)) {
    std::ifstream in(run_json);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (!j.is_discarded()) burn_in = j.value("burn_in", burn_in);
  }
  const train::LossCurve curve = train::read_loss_curve(log.string());
  try {
    const train::Criteria c = train::criteria_from_run(curve, burn_in, margin);
    char text[256];
    std::snprintf(text, sizeof text, "%g x the known-good run %s (burn-in %d)", margin,
                  log.string().c_str(), burn_in);
    source = text;
    return c;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("--criteria-from " + log.string() + ": " + e.what());
  }
}

}  // namespace xyolo::apps

namespace xyolo::apps {

void use_family_member(train::TrainOptions& o, const std::string& network, bool from_scratch,
                       bool quiet, const std::string& size) {
  const train::FamilyMember& member =
      network.empty() ? train::default_member() : train::family_member(network);
  dataset::ReadOptions read;
  read.darknet_lists = {"train"};
  train::XyoloCfgOptions cfg;
  const dataset::Export train_list = dataset::read_darknet(o.dataset, read);
  cfg.classes = int(dataset::class_names_of(train_list).size());
  std::vector<std::pair<int, int>> sizes;
  for (const dataset::ImageEntry& image : train_list.images)
    sizes.emplace_back(image.width, image.height);
  std::tie(cfg.width, cfg.height) =
      size.empty() ? train::member_input(member, sizes) : parse_size(size);
  o.cfg_text = train::member_cfg(member, cfg);
  const std::string input = std::to_string(cfg.width) + "x" + std::to_string(cfg.height);
  o.cfg_source =
      "built in: " + member.name + " for " + std::to_string(cfg.classes) + " classes at " + input;
  if (!quiet) std::cerr << "train: " << member.name << " at " << input << "\n";
  if (o.augment_config.empty()) o.augment_config = train::kDefaultAugment;
  if (from_scratch || !o.init_weights.empty()) return;
  const std::filesystem::path base = std::filesystem::path(shipped_models_dir()) / member.name;
  if (!std::filesystem::exists(base / "model.json")) {
    if (!quiet)
      std::cerr << "train: no shipped base " << base.string()
                << " (scripts/make-base-models.sh makes it): training from scratch\n";
    return;
  }
  ModelOptions model;
  model.model = base.string();
  const ModelFiles files = resolve_model(model);
  o.init_cfg = files.cfg, o.init_weights = files.weights;
  if (!quiet)
    std::cerr << "train: " << member.name << ", starting from its shipped base " << base.string()
              << " (--from-scratch to opt out)\n";
}

namespace {

std::atomic<bool> interrupted{false};
std::atomic<long> first_interrupt_s{0};

// One keypress can arrive twice (`timeout` signals the process and then its group): a second
// Ctrl-C kills only 2 s or more after the first.
void on_interrupt(int) {
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  if (!interrupted) {
    first_interrupt_s = long(now.tv_sec);
    interrupted = true;
  } else if (long(now.tv_sec) - first_interrupt_s >= 2) {
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
  }
}

}  // namespace

const std::atomic<bool>* catch_interrupts() {
  std::signal(SIGINT, on_interrupt);
  return &interrupted;
}

}  // namespace xyolo::apps
