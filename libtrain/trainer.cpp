#include "xyolo/train/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "model_folder.h"
#include "run_lock.h"
#include "xyolo/dataset/augment.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/train/augment_from_cfg.h"
#include "xyolo/train/charts.h"
#include "xyolo/train/checkpoint.h"
#include "xyolo/train/durations.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/fast_kernels.h"
#include "xyolo/train/init.h"
#include "xyolo/train/multi_scale.h"
#include "xyolo/train/optimizer.h"
#include "xyolo/train/schedule.h"
#include "xyolo/train/training_data.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace xyolo::train {

namespace {

// The environment that sets how OpenMP's threads wait between parallel regions (it moves the
// training rate by 10% or more: docs/benchmarks.md), as run.json records it.
std::string openmp_wait_setting() {
  std::string setting;
  for (const char* name : {"GOMP_SPINCOUNT", "OMP_WAIT_POLICY"})
    if (const char* value = std::getenv(name))
      setting += (setting.empty() ? "" : " ") + std::string(name) + "=" + value;
  return setting.empty() ? "libgomp's default" : setting;
}

const char* const kLossHeader = "iteration,images,loss,avg_loss,lr,images_per_s,elapsed_s,map50";

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// "run/" as "run": the folder's own name is needed to build it beside itself.
fs::path folder_path(const std::string& path) {
  fs::path folder = fs::path(path).lexically_normal();
  if (!folder.has_filename() && folder.has_relative_path()) folder = folder.parent_path();
  return folder;
}

nlohmann::json read_run_json(const fs::path& path) {
  const nlohmann::json run = nlohmann::json::parse(read_text(path), nullptr, false);
  if (run.is_discarded()) throw std::runtime_error(path.string() + ": not JSON");
  const auto problems = dataset::validate_against_schema(run, "run.schema.json");
  if (!problems.empty())
    throw std::runtime_error(path.string() +
                             ": not a run description: " + problems.front().message);
  return run;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0 : sum / double(v.size());
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The run: its folder, data, network and loop. One object so each step below stays short.
class Run {
 public:
  explicit Run(const TrainOptions& options) : o_(options), dir_(folder_path(options.out)) {}
  TrainResult go();

 private:
  void open_folder();
  void write_run_json();
  void default_evaluation_interval();
  void prepare_loss_log();
  void log_row(float loss, float rate, double images_per_s, double map);
  bool due(const Every& every, double last_s, int last_iteration) const;
  void plan(double seconds_per_iteration);
  double evaluate_validation();
  void save_checkpoint_now();
  bool check_early_abort();
  std::string verdict_shown_;  // the latest verdict for the progress line, e.g. "continue 97%"
  void finish(TrainResult& result);
  void draw_chart();
  void show_progress(float loss, float rate, double images_per_s, bool final);
  int build_network();
  void load_data();
  void plan_from_state();
  dataset::LoaderOptions loader_options(int mini_batch) const;
  std::string stop_reason() const;
  float step(dataset::BatchLoader& loader, std::vector<std::vector<TruthBox>>& truths);
  bool after_step(float loss, double& evaluating);
  std::string summary(const TrainResult& result) const;
  double elapsed() const { return state_.elapsed_s + seconds_since(start_); }
  double time_left() const;

  TrainOptions o_;
  fs::path dir_;
  nlohmann::json run_json_;
  std::unique_ptr<infer::Network> net_;
  std::unique_ptr<Engine> engine_;
  std::unique_ptr<infer::Detector> detector_;
  TrainingData data_;
  infer::NetOptions schedule_;
  RunState state_;
  MultiScale multi_scale_;
  std::atomic<int> planned_for_sizes_{0};  // state_.planned, for the loader's workers
  int fixed_iterations_ = 0;
  Clock::time_point start_ = Clock::now();
  std::ofstream loss_log_;
  std::vector<int> iterations_;
  std::vector<double> losses_, avg_losses_;
  std::vector<double> step_seconds_;
  std::vector<double> step_pixels_;  // the input's pixels at each of those steps (multi-scale)
  // Whole turns of the training loop without their evaluations (steps, logging, charts,
  // checkpoints): what the plan divides the budget by.
  std::vector<double> turn_seconds_;
  double eval_seconds_ = 0, last_eval_s_ = 0, last_checkpoint_s_ = 0, last_draw_s_ = -1e9;
  double last_plan_s_ = 0;
  int last_plan_iteration_ = 0;
  int last_eval_iteration_ = 0, last_checkpoint_iteration_ = 0;
  bool terminal_ = false;
  float rate_ = 0;  // the last step's learning rate
  double images_per_s_ = 0;
  int warmup_iterations_ = 0;  // the plan waits for these and a few seconds of this session
  Clock::time_point session_start_ = Clock::now();
  std::string abort_reason_;
  std::unique_ptr<RunLock> lock_;  // held from open_folder() on
};

void Run::open_folder() {
  if (o_.resume) {
    if (!fs::exists(dir_ / "run.json"))
      throw std::runtime_error(dir_.string() + ": no run.json to resume");
    lock_ = std::make_unique<RunLock>(dir_);
    run_json_ = read_run_json(dir_ / "run.json");
    if (o_.dataset.empty()) o_.dataset = run_json_["dataset"];
    o_.seed = run_json_["seed"];
    o_.budget_s = run_json_.value("budget_s", 0.0);
    o_.iterations = run_json_.value("iterations", 0);
    o_.augment_config = run_json_.value("augment", std::string());
    o_.cfg = (dir_ / "train.cfg").string();
    // Needed only while there is no checkpoint: the run then starts again from iteration 0.
    o_.init_weights = run_json_.value("init_from", std::string());
    o_.init_cfg = run_json_.value("init_cfg", std::string());
    // What decides the numbers stays the run's: the split and, unless given, the threads (their
    // count changes how sums are ordered).
    o_.validation_fraction = run_json_.value("validation_fraction", o_.validation_fraction);
    if (o_.threads <= 0) o_.threads = run_json_.value("threads", 2);
    if (o_.evaluate_every.seconds <= 0 && o_.evaluate_every.iterations <= 0 &&
        run_json_.contains("evaluate_every")) {  // which iterations are evaluated picks the best
      o_.evaluate_every.seconds = run_json_["evaluate_every"].value("seconds", 0.0);
      o_.evaluate_every.iterations = run_json_["evaluate_every"].value("iterations", 0);
    }
    // The verdict's criteria, unless given again (a shown verdict's too: retrain --resume).
    if (run_json_.contains("early_abort") && o_.criteria_source == TrainOptions{}.criteria_source) {
      const nlohmann::json& e = run_json_["early_abort"];
      o_.criteria = {e.value("burn_in", o_.criteria.burn_in_loss),
                     e.value("final", o_.criteria.final_loss)};
      o_.criteria_source = e.value("criteria_source", o_.criteria_source);
    }
    default_evaluation_interval();
    return;
  }
  if (fs::exists(dir_) && !fs::is_empty(dir_))
    throw std::runtime_error(dir_.string() +
                             ": exists and is not empty (give --resume to continue that run, or "
                             "another -o)");
  if (o_.dataset.empty() || (o_.cfg.empty() && o_.cfg_text.empty()))
    throw std::invalid_argument("a run needs a dataset and a cfg");
  const std::string cfg_text = o_.cfg.empty() ? o_.cfg_text : read_text(o_.cfg);
  default_evaluation_interval();
  const infer::Cfg cfg = infer::parse_cfg(cfg_text, o_.cfg.empty() ? "train.cfg" : o_.cfg);
  const infer::CfgSection& net_section = cfg.sections.front();
  // The folder appears whole, with train.cfg and run.json, or not at all: killed at any moment
  // after this, it is a run that --resume continues (from iteration 0 until a checkpoint exists).
  dataset::remove_leftovers_of_killed_runs(dir_.string());
  const fs::path building = dataset::temporary_sibling(dir_.string(), "partial");
  fs::remove_all(building);
  fs::create_directories(building);
  dataset::write_file_atomically((building / "train.cfg").string(), cfg_text);
  run_json_ = {
      {"version", 1},
      {"xyolo_version", "0.1"},
      {"dataset", o_.dataset},
      {"cfg", "train.cfg"},
      {"cfg_source", o_.cfg_source.empty() ? o_.cfg : o_.cfg_source},
      {"cfg_sha256", dataset::sha256_file((building / "train.cfg").string())},
      {"init_from", o_.init_weights},
      {"init_cfg", o_.init_cfg},
      {"augment", o_.augment_config},
      {"seed", o_.seed},
      {"threads", o_.threads},
      {"validation_fraction", o_.validation_fraction},
      {"evaluate_every",
       {{"seconds", o_.evaluate_every.seconds}, {"iterations", o_.evaluate_every.iterations}}},
      // As the cfg says them, so that this first run.json is whole (go() checks them).
      {"batch", net_section.get_int("batch", 1)},
      {"subdivisions", net_section.get_int("subdivisions", 1)},
      {"openmp_wait", openmp_wait_setting()},
      {"budget_s", o_.budget_s},
      {"iterations", o_.iterations},
      {"planned_iterations", 0},
      {"burn_in", 0},
      {"steps", nlohmann::json::array()}};
  dataset::write_file_atomically((building / "run.json").string(), run_json_.dump(2) + "\n");
  if (fs::exists(dir_)) fs::remove(dir_);  // empty, as checked above
  fs::rename(building, dir_);
  lock_ = std::make_unique<RunLock>(dir_);
  o_.cfg = (dir_ / "train.cfg").string();
}

// Without --eval-every: a twelfth of the budget, within 30 s .. 5 min, else every 3 minutes.
void Run::default_evaluation_interval() {
  if (o_.evaluate_every.seconds <= 0 && o_.evaluate_every.iterations <= 0)
    o_.evaluate_every.seconds = o_.budget_s > 0 ? std::clamp(o_.budget_s / 12, 30.0, 300.0) : 180;
}

void Run::write_run_json() {
  run_json_["planned_iterations"] = state_.planned;
  run_json_["burn_in"] = schedule_.burn_in;
  run_json_["steps"] = schedule_.steps;
  dataset::write_file_atomically((dir_ / "run.json").string(), run_json_.dump(2) + "\n");
}

void Run::prepare_loss_log() {
  const fs::path path = dir_ / "loss.csv";
  std::string kept = std::string(kLossHeader) + "\n";
  if (o_.resume && fs::exists(path)) {  // rows after the checkpoint are redone
    std::istringstream in(read_text(path));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<double> f;
      std::stringstream fields(line);
      for (std::string cell; std::getline(fields, cell, ',');)
        f.push_back(cell.empty() ? NAN : std::strtod(cell.c_str(), nullptr));
      if (f.size() < 4 || f[0] > state_.iteration) break;
      iterations_.push_back(int(f[0])), losses_.push_back(f[2]), avg_losses_.push_back(f[3]);
      kept += line + "\n";
    }
  }
  dataset::write_file_atomically(path.string(), kept);
  loss_log_.open(path, std::ios::app);
  if (!loss_log_) throw std::runtime_error(path.string() + ": cannot write");
}

void Run::log_row(float loss, float rate, double images_per_s, double map) {
  char row[256];
  std::snprintf(row, sizeof row, "%d,%llu,%.6f,%.6f,%.8g,%.1f,%.2f,", state_.iteration,
                (unsigned long long)state_.images, loss, state_.avg_loss, rate, images_per_s,
                elapsed());
  loss_log_ << row;
  if (map >= 0) loss_log_ << map;
  loss_log_ << "\n" << std::flush;
  iterations_.push_back(state_.iteration), losses_.push_back(loss);
  avg_losses_.push_back(state_.avg_loss);
}

bool Run::due(const Every& every, double last_s, int last_iteration) const {
  // At multiples of the interval, not counted from the last time: a resumed run evaluates at the
  // same iterations as an uninterrupted one, and so keeps the same best weights (the kill loop
  // found a resume from iteration 14 evaluating at 22 instead of 16).
  if (every.iterations > 0)
    return state_.iteration % every.iterations == 0 && state_.iteration != last_iteration;
  return elapsed() - last_s >= every.seconds;
}

double Run::time_left() const {
  if (o_.budget_s > 0) return std::max(0.0, o_.budget_s - elapsed());
  const double per = median(step_seconds_);
  return per * std::max(0, state_.planned - state_.iteration);
}

// Iterations that fit what is left of the budget after the evaluations still to come and the final
// one on the validation and test images.
void Run::plan(double per_iteration) {
  const double left = o_.budget_s - elapsed() -
                      final_block_extra_seconds(multi_scale_, per_iteration, mean(step_pixels_));
  const double evaluations = o_.evaluate_every.iterations > 0
                                 ? left / per_iteration / o_.evaluate_every.iterations
                                 : left / std::max(1.0, o_.evaluate_every.seconds);
  const double per_image = eval_seconds_ / std::max<size_t>(1, data_.validation.size());
  const double final_work = per_image * double(data_.validation.size() + data_.test.size()) + 1;
  const bool burnt_in = state_.iteration >= schedule_.burn_in;
  const int burn_in = schedule_.burn_in;
  const std::vector<int> steps = schedule_.steps;
  const int planned = state_.planned;
  state_.planned = iterations_in_budget(left - evaluations * eval_seconds_ - final_work,
                                        per_iteration, state_.iteration);
  schedule_ = scale_schedule(net_->options(), state_.planned);
  if (burnt_in) schedule_.burn_in = burn_in;  // a longer plan must not bring burn-in back
  // A step already taken stays where it was taken; the ones ahead follow the new plan.
  for (size_t k = 0; k < schedule_.steps.size() && k < steps.size(); ++k) {
    if (steps[k] > 0 && state_.iteration >= steps[k]) schedule_.steps[k] = steps[k];
    if (k > 0) schedule_.steps[k] = std::max(schedule_.steps[k], schedule_.steps[k - 1]);
  }
  state_.burn_in = schedule_.burn_in, state_.steps = schedule_.steps;
  last_plan_s_ = elapsed(), last_plan_iteration_ = state_.iteration;
  // Revised at every iteration of burn-in: written only when it changed.
  if (state_.planned != planned || schedule_.burn_in != burn_in || schedule_.steps != steps)
    write_run_json();
}

double Run::evaluate_validation() {
  if (data_.validation.empty()) return -1;
  const auto start = Clock::now();
  copy_parameters(*net_, detector_->network());
  const double map = evaluate_images(*detector_, data_.validation, data_.class_names).map;
  eval_seconds_ = seconds_since(start);
  state_.validation_maps.emplace_back(state_.iteration, map);
  if (map > state_.best_map) {
    state_.best_map = map, state_.best_iteration = state_.iteration;
    net_->header().seen = state_.images;  // this iteration's (it held the last checkpoint's)
    net_->save_weights((dir_ / "best.weights").string());
  }
  last_eval_s_ = elapsed(), last_eval_iteration_ = state_.iteration;
  return map;
}

void Run::save_checkpoint_now() {
  state_.elapsed_s = elapsed();
  start_ = Clock::now();
  save_checkpoint((dir_ / "checkpoint.bin").string(), *engine_, state_);
  net_->header().seen = state_.images;
  net_->save_weights((dir_ / "last.weights").string());
  last_checkpoint_s_ = elapsed(), last_checkpoint_iteration_ = state_.iteration;
}

// The verdict after burn-in: the loss curve's, and the validation mAP's (still 0 at a third of
// the plan is a failure the loss cannot show).
bool Run::check_early_abort() {
  if (!(o_.early_abort || o_.show_verdict) || state_.planned == 0 ||
      state_.iteration <= schedule_.burn_in)
    return false;
  LossCurve curve;
  curve.iteration = iterations_, curve.loss = losses_, curve.avg_loss = avg_losses_;
  curve.validation_map = state_.validation_maps;
  curve.format = "xyolo";
  const int first_step =
      schedule_.policy == "steps" && !schedule_.steps.empty() ? schedule_.steps[0] : 0;
  const Verdict v = judge(curve, state_.planned, schedule_.burn_in, o_.criteria, 0.95, first_step);
  verdict_shown_ = cv::format("%s %.0f%%", v.verdict.c_str(), 100 * v.probability);
  const bool abort = o_.early_abort && v.verdict == "abort";  // at 0.95: that sure, or a rule's
  if (o_.show_verdict || o_.early_abort) {                    // the latest verdict, read by a sweep
    const nlohmann::json verdict = verdict_document(v, curve, o_.criteria, o_.criteria_source,
                                                    state_.planned, schedule_.burn_in, first_step);
    dataset::write_file_atomically((dir_ / "verdict.json").string(), verdict.dump(2) + "\n");
    dataset::write_image_atomically(
        (dir_ / "loss-check.png").string(),
        loss_check_chart(curve, v, state_.planned, schedule_.burn_in, o_.criteria));
  }
  if (abort) abort_reason_ = v.reason;
  return abort;
}

void Run::draw_chart() {
  char title[200];
  std::snprintf(title, sizeof title,
                "xyolo train: iteration %d of %d, avg loss %.3f, best mAP %.1f%%", state_.iteration,
                state_.planned, state_.avg_loss, 100 * std::max(0.0, state_.best_map));
  dataset::write_image_atomically(
      (dir_ / "chart.png").string(),
      training_chart(iterations_, losses_, avg_losses_, state_.validation_maps,
                     std::max(state_.planned, state_.iteration), title));
}

void Run::show_progress(float loss, float rate, double images_per_s, bool final) {
  if (!o_.progress) return;
  const double now = elapsed();
  if (!final && now - last_draw_s_ < (terminal_ ? 0.25 : 30)) return;
  last_draw_s_ = now;
  char line[256];
  const std::string map = state_.validation_maps.empty()
                              ? std::string("-")
                              : cv::format("%.1f%%", 100 * state_.validation_maps.back().second);
  std::snprintf(
      line, sizeof line,
      "train: %d/%s  loss %.3f  avg %.3f  lr %.2g  %.0f img/s  mAP %s  %s left%s%s",
      state_.iteration, state_.planned ? std::to_string(state_.planned).c_str() : "(planning)",
      loss, state_.avg_loss, rate, images_per_s, map.c_str(), duration_text(time_left()).c_str(),
      verdict_shown_.empty() ? "" : "  verdict ", verdict_shown_.c_str());
  if (terminal_)
    *o_.progress << "\r\033[K" << line << (final ? "\n" : "") << std::flush;
  else
    *o_.progress << line << "\n" << std::flush;
}

// Last checkpoint, validation and test evaluation with the best weights, the model folder.
void Run::finish(TrainResult& result) {
  save_checkpoint_now();
  if (state_.validation_maps.empty() || state_.validation_maps.back().first != state_.iteration)
    evaluate_validation();
  if (!fs::exists(dir_ / "best.weights"))  // no validation images: the last weights are the best
    fs::copy_file(dir_ / "last.weights", dir_ / "best.weights",
                  fs::copy_options::overwrite_existing);
  detector_->network().load_weights((dir_ / "best.weights").string());
  nlohmann::json metrics;
  if (!data_.test.empty()) {
    const infer::Evaluation e = evaluate_images(*detector_, data_.test, data_.class_names);
    result.test_map = e.map;
    metrics = test_metrics(e, data_.test.size());
  }
  ModelProvenance provenance;
  provenance.iterations = state_.iteration, provenance.images = state_.images;
  provenance.seconds = state_.elapsed_s, provenance.best_iteration = state_.best_iteration;
  provenance.validation_map50 = state_.best_map;
  provenance.dataset = o_.dataset, provenance.seed = o_.seed;
  write_model_folder(dir_ / "model", dir_ / "train.cfg", dir_ / "best.weights", *net_,
                     data_.class_names, provenance, metrics);
  draw_chart();
  result.iterations = state_.iteration, result.planned = state_.planned;
  result.avg_loss = state_.avg_loss, result.best_map = state_.best_map;
  result.elapsed_s = state_.elapsed_s;
}

// The network from the cfg (with --init-from's weights, or the checkpoint's state), its engine
// and the detector that evaluates it. Returns the mini-batch.
int Run::build_network() {
  net_ = std::make_unique<infer::Network>(infer::Network::from_cfg_file(o_.cfg));
  const infer::NetOptions& cfg = net_->options();
  if (cfg.batch % cfg.subdivisions)
    throw std::invalid_argument(o_.cfg + ": batch must be a multiple of subdivisions");
  const int mini_batch = cfg.batch / cfg.subdivisions;
  initialize_like_darknet(*net_, o_.seed);
  const bool from_checkpoint = o_.resume && fs::exists(dir_ / "checkpoint.bin");
  if (!o_.init_weights.empty() && !from_checkpoint) {
    infer::Network old = infer::Network::from_cfg_file(o_.init_cfg);
    old.load_weights(o_.init_weights);
    const InitFromReport report = init_from(*net_, old);
    if (o_.progress)
      *o_.progress << "init-from " << o_.init_weights << ": " << report.description << "\n";
  }
  multi_scale_ = multi_scale_of(*net_);
  engine_ = std::make_unique<Engine>(*net_, mini_batch);
  detector_ = std::make_unique<infer::Detector>(infer::Network::from_cfg_file(o_.cfg));
  if (from_checkpoint) state_ = load_checkpoint((dir_ / "checkpoint.bin").string(), *engine_);
  fixed_iterations_ = o_.budget_s > 0 ? 0 : o_.iterations > 0 ? o_.iterations : cfg.max_batches;
  if (o_.budget_s <= 0 && fixed_iterations_ <= 0)
    throw std::invalid_argument(o_.cfg + ": no budget, no --iterations and no max_batches");
  return mini_batch;
}

// The dataset's splits, checked against the cfg's classes, and what run.json records of them.
void Run::load_data() {
  TrainingDataOptions data_options;
  data_options.validation_fraction = o_.validation_fraction;
  data_options.seed = o_.seed;
  data_options.threads = o_.threads;
  data_ = load_training_data(o_.dataset, data_options);
  const int classes = [&] {
    for (const auto& layer : net_->layers())
      if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get())) return yolo->classes;
    return 0;
  }();
  if (classes != int(data_.class_names.size()))
    throw std::runtime_error(o_.cfg + ": the cfg has " + std::to_string(classes) +
                             " classes, the dataset " + std::to_string(data_.class_names.size()) +
                             " (xyolo init-cfg writes a cfg for the dataset)");
  const infer::NetOptions& cfg = net_->options();
  run_json_["images"] = {{"train", data_.train.size()},
                         {"validation", data_.validation.size()},
                         {"test", data_.test.size()}};
  run_json_["validation_groups"] = data_.validation_groups;
  run_json_["classes"] = data_.class_names;
  run_json_["batch"] = cfg.batch, run_json_["subdivisions"] = cfg.subdivisions;
  if (multi_scale_.on())
    run_json_["multi_scale"] = {
        {"factor", multi_scale_.factor},
        {"step", multi_scale_.step},
        {"largest", {multi_scale_.largest().width, multi_scale_.largest().height}}};
  if (o_.early_abort || o_.show_verdict)  // the verdict's criteria, kept for --resume
    run_json_["early_abort"] = {{"burn_in", o_.criteria.burn_in_loss},
                                {"final", o_.criteria.final_loss},
                                {"criteria_source", o_.criteria_source},
                                {"stops", o_.early_abort}};
}

// The learning-rate schedule: the fixed iteration count's, or a resumed run's own plan.
void Run::plan_from_state() {
  if (state_.planned == 0 && fixed_iterations_ > 0) state_.planned = fixed_iterations_;
  schedule_ = state_.planned ? scale_schedule(net_->options(), state_.planned) : net_->options();
  if (state_.planned && fixed_iterations_ == 0) {  // resumed: the plan stays as it was
    schedule_.burn_in = state_.burn_in, schedule_.steps = state_.steps;
  }
  state_.burn_in = schedule_.burn_in, state_.steps = schedule_.steps;
  last_plan_s_ = elapsed(), last_plan_iteration_ = state_.iteration;
  planned_for_sizes_ = state_.planned;
}

dataset::LoaderOptions Run::loader_options(int mini_batch) const {
  dataset::LoaderOptions options;
  options.batch = mini_batch;
  options.workers = std::max(1, o_.threads);
  options.seed = o_.seed;
  options.first_batch = uint64_t(state_.iteration) * uint64_t(net_->options().subdivisions);
  options.cache_bytes = o_.cache_bytes;
  // The step's OpenMP threads first; the workers fill its gaps. Measured (docs/benchmarks.md,
  // training): nice 19 against 5 and 10, 660-730 against 530-610 images/s, with the app's short
  // OpenMP spin (apps/main.cpp) that lets the step's threads sleep in its gaps.
  options.worker_nice = 19;
  options.caller_threads = std::max(1, o_.threads);
  options.augment = training_augment(o_.augment_config, *net_);
  if (multi_scale_.on())
    options.output_size = [this, subdivisions = net_->options().subdivisions](uint64_t batch) {
      const InputSize size = multi_scale_size(multi_scale_, o_.seed, int(batch / subdivisions),
                                              planned_for_sizes_.load());
      return cv::Size(size.width, size.height);
    };
  return options;
}

// Why the loop ends before this iteration ("" while it goes on), as TrainResult::outcome says it.
std::string Run::stop_reason() const {
  if (o_.stop && o_.stop->load()) return "interrupted";
  if (state_.planned > 0 && state_.iteration >= state_.planned) return "finished";
  if (o_.budget_s > 0 && time_left() <= 0) return "budget";
  if ((o_.stop_at.iterations > 0 && state_.iteration >= o_.stop_at.iterations) ||
      (o_.stop_at.seconds > 0 && elapsed() >= o_.stop_at.seconds))
    return "paused";
  return "";
}

// One iteration: the mini-batches' forward and backward, Darknet's update, the average loss and
// the step's time. Returns the iteration's loss.
float Run::step(dataset::BatchLoader& loader, std::vector<std::vector<TruthBox>>& truths) {
  const auto start = Clock::now();
  const infer::NetOptions& cfg = net_->options();
  float loss = 0;
  for (int s = 0; s < cfg.subdivisions; ++s) {
    const dataset::Batch& batch = loader.next();
    engine_->resize_input(batch.width, batch.height);  // multi-scale: the batch's size
    for (size_t b = 0; b < truths.size(); ++b) {
      truths[b].clear();
      for (const auto& box : batch.boxes[b])
        truths[b].push_back({box.cls, float(box.cx), float(box.cy), float(box.w), float(box.h)});
    }
    loss += engine_->forward_backward(batch.images.data(), truths) / float(cfg.subdivisions);
  }
  ++state_.iteration;
  state_.images += uint64_t(cfg.batch);
  rate_ = learning_rate(schedule_, state_.iteration);
  engine_->update(rate_, cfg.batch);
  if (!std::isfinite(loss) || loss > 1e6)
    throw TrainingDiverged(
        "the loss became " +
        std::string(std::isfinite(loss) ? "explosive (" + std::to_string(loss) + ")" : "NaN") +
        " at iteration " + std::to_string(state_.iteration) + " (learning rate " +
        cv::format("%.3g", rate_) +
        "): lower learning_rate or raise burn_in in the cfg, and check the labels (xyolo "
        "validate); the last checkpoint in " +
        dir_.string() + " is kept");
  state_.avg_loss = state_.avg_loss < 0 ? loss : state_.avg_loss * .9 + loss * .1;
  step_seconds_.push_back(seconds_since(start));
  step_pixels_.push_back(double(net_->input_shape().w) * net_->input_shape().h);
  if (step_seconds_.size() > 50) step_seconds_.erase(step_seconds_.begin());
  if (step_pixels_.size() > 50) step_pixels_.erase(step_pixels_.begin());
  images_per_s_ = cfg.batch / median(step_seconds_);
  return loss;
}

// What follows a step: the validation at its interval, the plan revised, the loss log, the chart,
// the checkpoint, the verdict. Returns whether the verdict stops the run; `evaluating` gets the
// seconds spent on the validation images.
bool Run::after_step(float loss, double& evaluating) {
  double map = -1;
  const auto evaluate = [&] {
    const auto start = Clock::now();
    map = evaluate_validation();
    evaluating += seconds_since(start);
  };
  if (due(o_.evaluate_every, last_eval_s_, last_eval_iteration_)) evaluate();
  const bool warm = state_.iteration >= warmup_iterations_ &&
                    seconds_since(session_start_) >= std::min(20.0, o_.budget_s * .03);
  // Planned after the warm-up, then again at each evaluation, every 5 s and every twentieth of
  // the plan until the last learning-rate step, and at every iteration of burn-in: the machine's
  // speed changes (other work, the first epoch's decoding), and burn-in's length and the steps
  // come from the plan. Fixed at the first step, a run slowed early by other work finished 9 of
  // its 45 minutes early; revised less often during burn-in, a plan made on a short run's slow
  // first steps ended its burn-in after 16 and 28 iterations (a sixth of that plan) and the runs
  // diverged.
  const int last_step = schedule_.steps.empty() ? state_.planned * 9 / 10 : schedule_.steps.back();
  const bool revise =
      state_.iteration < last_step &&
      (map >= 0 || state_.iteration < schedule_.burn_in || elapsed() - last_plan_s_ >= 5 ||
       state_.iteration - last_plan_iteration_ >= std::max(1, state_.planned / 20));
  if (o_.budget_s > 0 && warm && (state_.planned == 0 || revise)) {
    if (eval_seconds_ == 0 && !data_.validation.empty()) evaluate();
    plan(std::max(median(step_seconds_), mean(turn_seconds_)));
  }
  planned_for_sizes_ = state_.planned;
  log_row(loss, rate_, images_per_s_, map);
  if (map >= 0) draw_chart();
  if (due(o_.checkpoint_every, last_checkpoint_s_, last_checkpoint_iteration_))
    save_checkpoint_now();
  return map >= 0 && check_early_abort();
}

std::string Run::summary(const TrainResult& result) const {
  char text[512];
  std::snprintf(text, sizeof text,
                "%s after %d of %d iterations in %s: avg loss %.3f, best validation mAP@0.5 %s, "
                "test mAP@0.5 %s; model in %s",
                result.outcome.c_str(), result.iterations, result.planned,
                duration_text(result.elapsed_s).c_str(), result.avg_loss,
                result.best_map < 0 ? "-" : cv::format("%.1f%%", 100 * result.best_map).c_str(),
                result.test_map < 0 ? "-" : cv::format("%.1f%%", 100 * result.test_map).c_str(),
                (dir_ / "model").c_str());
  std::string message = text;
  if (!abort_reason_.empty()) message += "; early abort: " + abort_reason_;
  return message;
}

TrainResult Run::go() {
  terminal_ = o_.progress == &std::cerr && isatty(STDERR_FILENO);
  open_folder();
  set_training_threads(o_.threads);
  const int mini_batch = build_network();
  load_data();
  plan_from_state();
  write_run_json();
  prepare_loss_log();
  dataset::BatchLoader loader(data_.train, loader_options(mini_batch));

  start_ = Clock::now();
  last_eval_s_ = last_checkpoint_s_ = elapsed();
  last_eval_iteration_ = last_checkpoint_iteration_ = state_.iteration;
  warmup_iterations_ = state_.iteration + 5;
  session_start_ = Clock::now();
  std::vector<std::vector<TruthBox>> truths(static_cast<size_t>(mini_batch));
  TrainResult result;
  float loss = 0;
  while ((result.outcome = stop_reason()).empty()) {
    const auto turn_start = Clock::now();
    double evaluating = 0;  // seconds of this turn spent on the validation images
    loss = step(loader, truths);
    if (after_step(loss, evaluating)) {
      result.outcome = "aborted";
      break;
    }
    show_progress(loss, rate_, images_per_s_, false);
    turn_seconds_.push_back(seconds_since(turn_start) - evaluating);
    if (turn_seconds_.size() > 50) turn_seconds_.erase(turn_seconds_.begin());
  }
  engine_->resize_input(multi_scale_.cfg.width, multi_scale_.cfg.height);  // the model's size
  finish(result);
  show_progress(loss, rate_, images_per_s_, true);
  result.message = summary(result);
  return result;
}

}  // namespace

TrainResult train(const TrainOptions& options) {
  return Run(options).go();
}

}  // namespace xyolo::train
