// The sweep's space, its trials and their cfgs, and the successive-halving step. Running the
// trials is sweep_runner.cpp; the report is sweep_report.cpp.
#include "xyolo/train/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "xyolo/dataset/error.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/train/durations.h"
#include "xyolo/train/family.h"

namespace fs = std::filesystem;

namespace xyolo::train {

namespace {

std::string value_text(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";  // xnor=1, flip=0
  return v.dump();                                       // 200, 0.001
}

// "320x256" -> {320, 256}; false unless both are positive multiples of 32 (the YOLO heads' stride).
bool parse_input(const std::string& text, int& width, int& height) {
  char x = 0, rest = 0;
  std::istringstream in(text);
  if (!(in >> width >> x >> height) || (x != 'x' && x != 'X') || (in >> rest)) return false;
  return width >= 32 && height >= 32 && width % 32 == 0 && height % 32 == 0;
}

// network, input, augment and anchors choose the trial's network and what xyolo train is given;
// every other name is a cfg key.
bool is_train_option(const std::string& name) {
  return name == "network" || name == "input" || name == "augment" || name == "anchors";
}

bool parse_count(const std::string& text, int& count) {
  std::istringstream in(text);
  char rest = 0;
  return (in >> count) && !(in >> rest) && count > 0;
}

// A cfg parameter's address: "learning_rate" -> net/-1/learning_rate, "yolo.iou_loss" ->
// yolo/-1/iou_loss, "convolutional.3.filters" -> convolutional/3/filters.
struct CfgAddress {
  std::string section;
  int index = -1;
  std::string key;
};

bool parse_address(const std::string& name, CfgAddress& a) {
  std::vector<std::string> parts;
  std::stringstream in(name);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  if (parts.empty() || std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    return false;
  if (parts.size() == 1) a = {"net", -1, parts[0]};
  if (parts.size() == 2) a = {parts[0], -1, parts[1]};
  if (parts.size() == 3) {
    if (parts[1].size() > 6 || !std::all_of(parts[1].begin(), parts[1].end(), ::isdigit))
      return false;
    a = {parts[0], std::stoi(parts[1]), parts[2]};
  }
  return parts.size() <= 3;
}

}  // namespace

std::string SweepSpace::criteria_from_for(const std::string& network) const {
  for (const std::string& key : {network, std::string()})
    if (const auto it = criteria_from.find(key); it != criteria_from.end()) return it->second;
  return "";
}

std::string Trial::label() const {
  std::string text;
  for (const auto& [name, value] : values) text += (text.empty() ? "" : " ") + name + "=" + value;
  return text;
}

SweepSpace parse_sweep_space(const std::string& text, const std::string& file) {
  const nlohmann::json j = dataset::parse_yaml_config(
      text, file, "sweep-space.schema.json",
      "a sweep space is a map (budget or iterations, rungs, keep, parameters, ...)");
  const auto at = [&](const std::vector<std::string>& path) {
    return dataset::SourceLocation{file, dataset::yaml_line(text, file, path)};
  };
  SweepSpace s;
  s.file = file;
  if (j.contains("budget") == j.contains("iterations"))
    throw dataset::InputError(at({}), "give each trial's budget (e.g. budget: 15m) or iterations");
  if (j.contains("budget")) {
    try {
      s.budget_s = parse_duration(j["budget"].get<std::string>(), "budget");
    } catch (const std::invalid_argument& e) {
      throw dataset::InputError(at({"budget"}), e.what());
    }
  }
  s.iterations = j.value("iterations", 0);
  s.rungs = j.value("rungs", s.rungs);
  s.keep = j.value("keep", s.keep);
  s.search = j.value("search", s.search);
  s.trials = j.value("trials", 0);
  s.seed = j.value("seed", s.seed);
  s.network = j.value("network", default_member().name);
  s.from_scratch = j.value("from_scratch", false);
  s.criteria = j.value("criteria", std::string());
  if (j.contains("criteria") && j.contains("criteria_from"))
    throw dataset::InputError(at({"criteria_from"}), "give criteria or criteria_from, not both");
  if (j.contains("criteria_from")) {  // one path, or {network: path}
    nlohmann::json references = j["criteria_from"];
    if (references.is_string()) references = {{"", references}};
    for (const auto& [network, path] : references.items()) {
      std::vector<std::string> where = {"criteria_from"};
      if (!network.empty()) where.push_back(network);
      if (!network.empty() && !is_family_member(network))
        throw dataset::InputError(at(where), "criteria_from: '" + network +
                                                 "' is not a network of the family (" +
                                                 family_names() + ")");
      fs::path reference = path.get<std::string>();
      if (reference.is_relative()) reference = fs::path(file).parent_path() / reference;
      if (!fs::exists(reference))
        throw dataset::InputError(at(where),
                                  reference.string() + " does not exist (a run folder or a log)");
      s.criteria_from[network] = fs::absolute(reference).lexically_normal().string();
    }
  }
  if (!is_family_member(s.network))
    throw dataset::InputError(
        at({"network"}),
        "'" + s.network + "' is not a network of the family (" + family_names() + ")");
  if (s.search == "random" && s.trials == 0)
    throw dataset::InputError(at({"search"}), "a random search needs trials: N");
  if (s.iterations > 0 && s.rungs > s.iterations)
    throw dataset::InputError(at({"rungs"}), "more rungs than iterations");
  // In the file's order (a JSON object sorts its keys): the grid varies the last one fastest.
  struct Parameter {
    int line;
    std::string name;
    std::vector<std::string> values;
  };
  std::vector<Parameter> parameters;
  for (const auto& [name, values] : j["parameters"].items()) {
    const int line = dataset::yaml_line(text, file, {"parameters", name});
    std::vector<std::string> texts;
    for (const auto& v : values) texts.push_back(value_text(v));
    for (const std::string& v : texts) {
      int w = 0, h = 0, count = 0;
      CfgAddress address;
      if (name == "network" && !is_family_member(v))
        throw dataset::InputError({file, line},
                                  "network '" + v + "' is not one of " + family_names());
      if (name == "input" && !parse_input(v, w, h))
        throw dataset::InputError(
            {file, line}, "input '" + v + "': expected WxH, both multiples of 32 (e.g. 320x256)");
      if (name == "anchors" && !parse_count(v, count))
        throw dataset::InputError({file, line},
                                  "anchors '" + v + "': expected how many (a positive integer)");
      if (!is_train_option(name) && !parse_address(name, address))
        throw dataset::InputError({file, line},
                                  "parameter '" + name +
                                      "': expected network, input, augment, anchors, KEY, "
                                      "SECTION.KEY or SECTION.N.KEY");
    }
    parameters.push_back({line, name, texts});
  }
  std::sort(parameters.begin(), parameters.end(),
            [](const Parameter& a, const Parameter& b) { return a.line < b.line; });
  for (Parameter& p : parameters) {
    s.parameters.emplace_back(p.name, std::move(p.values));
    s.parameter_lines.push_back(p.line);
  }
  return s;
}

SweepSpace read_sweep_space(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw dataset::InputError({path, 0}, "cannot read the space file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_sweep_space(text.str(), path);
}

std::vector<Trial> sample_trials(const SweepSpace& space) {
  // The grid, last parameter fastest; a random search takes a seeded shuffle of it (distinct
  // trials), or independent draws when the grid is too large to list.
  double combinations = 1;
  for (const auto& [name, values] : space.parameters) combinations *= double(values.size());
  const auto combination = [&](uint64_t n) {
    Trial t;
    std::vector<std::pair<std::string, std::string>> values(space.parameters.size());
    for (size_t k = space.parameters.size(); k-- > 0;) {
      const auto& choices = space.parameters[k].second;
      values[k] = {space.parameters[k].first, choices[n % choices.size()]};
      n /= choices.size();
    }
    t.values = values;
    return t;
  };
  std::vector<uint64_t> picks;
  std::mt19937_64 rng(space.seed);
  if (space.search == "grid" || combinations <= 1e6) {
    picks.resize(size_t(combinations));
    std::iota(picks.begin(), picks.end(), 0);
    if (space.search == "random") {
      std::shuffle(picks.begin(), picks.end(), rng);
      picks.resize(std::min(picks.size(), size_t(space.trials)));
    }
  } else {
    for (int k = 0; k < space.trials; ++k) picks.push_back(rng() % uint64_t(combinations));
  }
  std::vector<Trial> trials;
  for (uint64_t n : picks) {
    trials.push_back(combination(n));
    trials.back().id = int(trials.size()) - 1;
  }
  return trials;
}

TrialSetup trial_setup(const SweepSpace& space, const Trial& trial, int classes,
                       const std::vector<dataset::BoxSize>& box_fractions) {
  const auto fail_at = [&](const std::string& name, const std::string& message) {
    const auto k = std::find_if(space.parameters.begin(), space.parameters.end(),
                                [&](auto& p) { return p.first == name; }) -
                   space.parameters.begin();
    throw dataset::InputError({space.file, space.parameter_lines[size_t(k)]},
                              "parameter '" + name + "': " + message);
  };
  TrialSetup setup;
  setup.network = space.network;
  setup.augment = kDefaultAugment;
  XyoloCfgOptions o;
  o.classes = classes;
  int anchors = 0;
  for (const auto& [name, value] : trial.values) {
    if (name == "network") setup.network = value;
    if (name == "input") parse_input(value, o.width, o.height);
    if (name == "augment") setup.augment = value;
    if (name == "anchors") parse_count(value, anchors);
  }
  try {
    if (anchors > 0) {  // k-means on the dataset's boxes at the trial's input size, as init-cfg
      std::vector<dataset::BoxSize> sizes;
      for (const auto& b : box_fractions) sizes.push_back({b.w * o.width, b.h * o.height});
      o.anchors = dataset::kmeans_anchors(sizes, anchors).anchors;
    }
    setup.cfg_text = member_cfg(family_member(setup.network), o);
  } catch (const std::invalid_argument& e) {  // too few boxes, or heads that cannot share them
    if (anchors == 0) throw;
    fail_at("anchors", e.what());
  }
  for (size_t k = 0; k < trial.values.size(); ++k) {
    const std::string& name = trial.values[k].first;    // not a structured binding: lambdas
    const std::string& value = trial.values[k].second;  // capture it only from C++20 on
    CfgAddress a;
    if (is_train_option(name) || !parse_address(name, a)) continue;
    if (set_cfg_key(setup.cfg_text, a.section, a.index, a.key, value) == 0)
      fail_at(name,
              setup.network + "'s cfg has no [" + a.section + "]" +
                  (a.index >= 0 ? " number " + std::to_string(a.index) + " (counted from 0)" : ""));
  }
  return setup;
}

std::vector<int> promote(const std::vector<TrialResult>& ran, double keep) {
  std::vector<const TrialResult*> eligible;
  for (const TrialResult& r : ran)
    if ((r.status == "paused" || r.status == "finished") && r.verdict != "abort")
      eligible.push_back(&r);
  std::sort(eligible.begin(), eligible.end(), [](const TrialResult* a, const TrialResult* b) {
    return a->validation_map > b->validation_map ||
           (a->validation_map == b->validation_map && a->id < b->id);
  });
  const size_t wanted = std::max<size_t>(1, size_t(std::ceil(keep * double(ran.size()) - 1e-9)));
  std::vector<int> ids;
  for (size_t k = 0; k < eligible.size() && k < wanted; ++k) ids.push_back(eligible[k]->id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::string trial_name(int id) {
  char text[16];
  std::snprintf(text, sizeof text, "%03d", id);
  return text;
}

std::vector<const TrialResult*> leaderboard_order(const std::vector<TrialResult>& results) {
  std::vector<const TrialResult*> order;
  for (const TrialResult& r : results) order.push_back(&r);
  std::stable_sort(order.begin(), order.end(), [](const TrialResult* a, const TrialResult* b) {
    return a->rung != b->rung ? a->rung > b->rung : a->validation_map > b->validation_map;
  });
  return order;
}

void mark_pareto_front(std::vector<TrialResult>& results) {
  // An aborted or failed trial's mAP is that of a run stopped early: not on the front.
  const auto measured = [](const TrialResult& r) {
    return r.validation_map >= 0 && r.latency_ms > 0 && r.status != "aborted" &&
           r.status != "failed";
  };
  for (TrialResult& a : results) {
    a.pareto = measured(a);
    for (const TrialResult& b : results)
      if (&a != &b && measured(a) && measured(b) && b.validation_map >= a.validation_map &&
          b.latency_ms <= a.latency_ms &&
          (b.validation_map > a.validation_map || b.latency_ms < a.latency_ms))
        a.pareto = false;
  }
}

}  // namespace xyolo::train
