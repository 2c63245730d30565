// xyolo retrain EXPORT... --images DIR... -o RUN [--budget 45m] [--baseline MODEL]: on-site
// retraining in one command, inside one wall-clock budget: convert (stop on errors), train from the
// shipped base with the default recipe, score on the test split, export the model folder and write
// RUN/report.html. Ctrl-C leaves a run that `xyolo retrain --resume -o RUN` continues.
// xyolo report RUN: rebuilds the report of a finished retrain (or train) run.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "command.h"
#include "dataset_options.h"
#include "model_files.h"
#include "runtime_options.h"
#include "train_options.h"
#include "xyolo/dataset/augment.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/train/augment_from_cfg.h"
#include "xyolo/train/report.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

namespace {

// The difference in test mAP below which the deploy line calls two models equal: one recipe's
// demo moved from 75.0% to 79.2% between two runs (docs/accuracy.md).
constexpr double kDefaultNoise = 0.04;

// What the budget keeps back from training for scoring, export and the report: 3% of it, within
// 5-60 s (measured: under a second for 15 test images, a few seconds for a few hundred).
double reserve_for_scoring(double budget_s) {
  return std::clamp(0.03 * budget_s, 5.0, 60.0);
}

// The known-good run a fine-tune's verdict is judged against: a fine-tuned curve is not on the
// paper's scale. A base ships a reference fine-tune (reference-fine-tune/: the same recipe from a
// base onto real sessions it had not seen) where one was made; else its own run's loss.csv, whose
// synthetic scenes make it too low for real data (docs/retrain.md). Empty: no base, the paper's.
std::string criteria_run_of(const std::string& base) {
  if (base.empty()) return "";
  const fs::path reference = fs::path(base) / "reference-fine-tune";
  if (fs::exists(reference / "loss.csv")) return reference.string();
  return fs::exists(fs::path(base) / "loss.csv") ? base : "";
}

struct RetrainCommand {
  ExportOptions input;
  std::string out, budget = "45m", baseline, network, init_from, resize, size, criteria_from;
  int iterations = 0;
  double noise = kDefaultNoise;
  bool resume = false, early_abort = false, from_scratch = false;
};

using Clock = std::chrono::steady_clock;

std::string clock_time_in(double seconds) {
  const std::time_t at = std::time(nullptr) + std::time_t(seconds);
  char text[16];
  std::strftime(text, sizeof text, "%H:%M:%S", std::localtime(&at));
  return text;
}

// A run's retrain.json, checked against schemas/retrain.schema.json: one error naming the file.
nlohmann::json read_retrain_record(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path.string() + ": no retrain run to resume");
  const nlohmann::json record = nlohmann::json::parse(in, nullptr, false);
  if (record.is_discarded()) throw std::invalid_argument(path.string() + ": not JSON");
  const auto problems = dataset::validate_against_schema(record, "retrain.schema.json");
  if (!problems.empty())
    throw std::invalid_argument(path.string() + ": not a retrain run record (" +
                                problems.front().message + ")");
  return record;
}

// The run's own record: the command's options (so --resume needs only -o), and each finished
// stage with its seconds.
struct RunRecord {
  nlohmann::json json;
  fs::path path;
  void save() const { dataset::write_file_atomically(path.string(), json.dump(2) + "\n"); }
  bool done(const std::string& stage) const { return json["stages"].contains(stage); }
  void finish(const std::string& stage, double seconds) {
    json["stages"][stage] = seconds;
    save();
  }
  double spent() const {
    double total = 0;
    for (const auto& [stage, seconds] : json["stages"].items()) total += seconds.get<double>();
    return total;
  }
};

nlohmann::json options_json(const RetrainCommand& c, double budget_s) {
  const ExportOptions& i = c.input;
  return {{"exports", i.exports},
          {"images", i.images},
          {"format", i.format},
          {"classes", i.classes},
          {"class_map", i.class_map},
          {"goalpost_boxes", i.goalpost_boxes},
          {"drop", i.drop},
          {"strict", i.strict},
          {"group_by", i.group_by},
          {"test_fraction", i.test_fraction},
          {"seed", i.seed},
          {"threads", i.threads},
          {"foot_min_side", i.min_side},
          {"foot_side_scale", i.side_scale},
          {"budget_s", budget_s},
          {"iterations", c.iterations},
          {"baseline", c.baseline},
          {"network", c.network},
          {"init_from", c.init_from},
          {"early_abort", c.early_abort},
          {"criteria_from", c.criteria_from},
          {"from_scratch", c.from_scratch},
          {"noise", c.noise},
          {"resize", c.resize},
          {"size", c.size}};
}

void options_from_json(const nlohmann::json& j, RetrainCommand& c) {
  ExportOptions& i = c.input;
  i.exports = j["exports"].get<std::vector<std::string>>();
  i.images = j["images"].get<std::vector<std::string>>();
  i.format = j["format"], i.classes = j["classes"], i.class_map = j["class_map"];
  i.goalpost_boxes = j["goalpost_boxes"], i.drop = j["drop"], i.strict = j["strict"];
  i.group_by = j["group_by"], i.test_fraction = j["test_fraction"], i.seed = j["seed"];
  i.threads = j["threads"], i.min_side = j["foot_min_side"], i.side_scale = j["foot_side_scale"];
  c.iterations = j["iterations"], c.baseline = j["baseline"], c.network = j["network"];
  c.init_from = j["init_from"], c.early_abort = j["early_abort"];
  c.criteria_from = j.value("criteria_from", "");
  c.from_scratch = j["from_scratch"], c.noise = j["noise"], c.resize = j.value("resize", "");
  c.size = j.value("size", "");
}

std::string reproduce_command(const RetrainCommand& c, double budget_s) {
  std::string command = "xyolo retrain";
  for (const std::string& e : c.input.exports) command += " " + e;
  for (const std::string& i : c.input.images) command += " --images " + i;
  command += " -o " + c.out;
  if (c.iterations > 0)
    command += " --iterations " + std::to_string(c.iterations);
  else
    command += " --budget " + std::to_string(int(budget_s)) + "s";
  if (!c.baseline.empty()) command += " --baseline " + c.baseline;
  if (!c.network.empty()) command += " --network " + c.network;
  if (!c.init_from.empty()) command += " --init-from " + c.init_from;
  if (c.from_scratch) command += " --from-scratch";
  if (!c.criteria_from.empty()) command += " --criteria-from " + c.criteria_from;
  if (!c.resize.empty()) command += " --resize " + c.resize;
  if (!c.size.empty()) command += " --size " + c.size;
  if (c.early_abort) command += " --early-abort";
  command += " --seed " + std::to_string(c.input.seed);
  return command;
}

class Stages {
 public:
  Stages(RunRecord& record, double budget_s, bool quiet)
      : record_(record), budget_s_(budget_s), quiet_(quiet) {}
  // Announces stage k of 5 with the whole run's expected end.
  void begin(int k, const std::string& name, const std::string& what) {
    started_ = Clock::now();
    if (quiet_) return;
    const double left = budget_s_ > 0 ? std::max(0.0, budget_s_ - record_.spent()) : 0;
    std::cerr << "retrain: [" << k << "/5] " << name << ": " << what;
    if (budget_s_ > 0) std::cerr << " (the run ends by " << clock_time_in(left) << ")";
    std::cerr << "\n";
  }
  void end(const std::string& name) {
    record_.finish(name, std::chrono::duration<double>(Clock::now() - started_).count());
  }

 private:
  RunRecord& record_;
  double budget_s_;
  bool quiet_;
  Clock::time_point started_;
};

// What the run's augmentation does to its train images, for the report: RUN/augment-preview.png
// (4 images, each with 3 augmented versions), drawn once.
void write_augmentation_preview(const fs::path& run, const fs::path& dataset_dir,
                                const fs::path& train_dir) {
  const fs::path png = run / "augment-preview.png";
  if (fs::exists(png)) return;
  std::ifstream in(train_dir / "run.json");
  const nlohmann::json record = nlohmann::json::parse(in);
  const infer::Network network = infer::Network::from_cfg_file((train_dir / "train.cfg").string());
  const dataset::AugmentConfig config =
      train::training_augment(record.value("augment", std::string()), network);
  dataset::write_image_atomically(
      png.string(),
      dataset::augmentation_preview(dataset::load_darknet_dataset(dataset_dir.string()), config, 4,
                                    4, record.value("seed", uint64_t(1))));
}

// The finished stages' seconds, in the order they run.
std::vector<std::pair<std::string, double>> stage_seconds(const nlohmann::json& stages) {
  std::vector<std::pair<std::string, double>> out;
  for (const char* stage : {"convert", "train", "score", "export"})
    if (stages.contains(stage)) out.emplace_back(stage, stages[stage].get<double>());
  return out;
}

// The trained model (and the baseline) scored on the dataset's test split, for the report.
train::ReportInputs score_for_report(const fs::path& run, const fs::path& dataset_dir,
                                     const fs::path& train_dir, const std::string& baseline,
                                     int threads) {
  ModelOptions trained;
  trained.model = (train_dir / "model").string();
  const ModelFiles files = resolve_model(trained);
  const std::vector<std::string> names =
      class_names(files, infer::Detector(files.cfg, files.weights).classes());
  train::ScoreOptions score;
  score.threads = threads;
  score.nms = files.thresholds.nms;
  score.evaluation.thresh = files.thresholds.confidence;
  train::ReportInputs report;
  report.title = "xyolo retrain: " + run.filename().string();
  report.dataset_dir = dataset_dir.string();
  report.train_dir = train_dir.string();
  report.augment_preview_png = (run / "augment-preview.png").string();
  report.model =
      train::score_model("new model", files.cfg, files.weights, names, report.dataset_dir, score);
  if (!baseline.empty()) {
    ModelOptions old;
    old.model = baseline;
    const ModelFiles b = resolve_model(old);
    report.baseline =
        train::score_model("baseline " + fs::path(baseline).filename().string(), b.cfg, b.weights,
                           class_names(b, int(names.size())), report.dataset_dir, score);
  }
  return report;
}

int run_retrain(RetrainCommand c) {
  const bool quiet = c.input.quiet;
  const fs::path run = fs::absolute(c.out).lexically_normal();
  RunRecord record{nlohmann::json::object(), run / "retrain.json"};
  double budget_s = 0;
  if (c.resume) {
    record.json = read_retrain_record(record.path);
    options_from_json(record.json["options"], c);
    budget_s = record.json["options"]["budget_s"];
  } else {
    if (c.input.exports.empty()) throw std::invalid_argument("give EXPORT... (or --resume)");
    if (fs::exists(run) && !fs::is_empty(run))
      throw std::invalid_argument(run.string() + " exists: choose another -o, or --resume");
    if (c.iterations <= 0) budget_s = parse_duration(c.budget, "--budget");
    if (!c.size.empty()) parse_size(c.size);  // a bad form stops the run before it starts
    if (!c.resize.empty()) parse_size(c.resize, "--resize");
    fs::create_directories(run);
    record.json = {{"version", 1},
                   {"options", options_json(c, budget_s)},
                   {"stages", nlohmann::json::object()}};
    record.save();
  }
  const int threads = c.input.threads > 0 ? c.input.threads
                                          : int(std::max(1u, std::thread::hardware_concurrency()));
  Stages stages(record, budget_s, quiet);
  const fs::path dataset_dir = run / "dataset", train_dir = run / "train",
                 model_dir = run / "model";

  // 1. Convert: the export(s) validated and split by recording; errors stop the run.
  if (!record.done("convert")) {
    stages.begin(1, "convert",
                 "validate and convert " + std::to_string(c.input.exports.size()) + " export(s)");
    const dataset::DatasetOptions options = dataset_options(c.input);
    dataset::Report report;
    const dataset::PreparedDataset data =
        dataset::prepare_dataset(export_inputs(c.input), options, report);
    if (!report.ok(options.strict)) {
      std::cerr << report.summary(options.strict);
      std::cerr << "xyolo: error: " << report.errors() << " error(s), " << report.warnings()
                << " warning(s) in the inputs: nothing trained (see above)\n";
      return 1;
    }
    dataset::WriteOptions write;
    write.overwrite = true;  // a conversion a killed run left half done
    if (!c.resize.empty()) write.resize = parse_size(c.resize, "--resize");
    const dataset::WriteSummary summary =
        dataset::write_darknet_dataset(data, dataset_dir.string(), options, write, report);
    if (!quiet) std::cerr << summary.text();
    stages.end("convert");
  }

  // 2. Train from the shipped base with the default recipe, in what is left of the budget.
  if (!record.done("train")) {
    train::TrainOptions o;
    o.dataset = dataset_dir.string();
    o.out = train_dir.string();
    o.seed = c.input.seed;
    o.threads = threads;
    o.early_abort = c.early_abort;
    o.show_verdict = true;  // in the progress line and the report; it stops only with --early-abort
    o.progress = quiet ? nullptr : &std::cerr;
    o.resume = fs::exists(train_dir / "run.json");
    std::string base;
    if (!o.resume) {
      if (!c.init_from.empty()) {
        ModelOptions model;
        model.model = c.init_from;
        const ModelFiles files = resolve_model(model);
        o.init_cfg = files.cfg, o.init_weights = files.weights;
        base = c.init_from;
      }
      use_family_member(o, c.network, c.from_scratch, quiet, c.size);
      if (base.empty() && !o.init_weights.empty())
        base = fs::path(o.init_weights).parent_path().string();
      const std::string reference =
          c.criteria_from.empty() ? criteria_run_of(base) : c.criteria_from;
      if (!reference.empty()) o.criteria = criteria_from(reference, 1.1, 1000, o.criteria_source);
    }
    if (c.iterations > 0) {
      o.iterations = c.iterations;
    } else {
      o.budget_s = budget_s - record.spent() - reserve_for_scoring(budget_s);
      if (o.budget_s < 5)
        throw std::invalid_argument("--budget " + c.budget + ": " +
                                    std::to_string(int(o.budget_s)) +
                                    " s left for training after the conversion; give more");
    }
    stages.begin(2, "train",
                 o.resume
                     ? "continue the interrupted training"
                     : "train " + (base.empty() ? std::string("from scratch") : "from " + base) +
                           "; verdict criteria " + o.criteria_source);
    o.stop = catch_interrupts();
    const train::TrainResult r = train::train(o);
    std::signal(SIGINT, SIG_DFL);
    if (!quiet) std::cerr << r.message << "\n";
    if (r.outcome == "interrupted") {
      std::cout << "resume with: xyolo retrain --resume -o " << c.out << "\n";
      return 130;
    }
    stages.end("train");
  }
  write_augmentation_preview(run, dataset_dir, train_dir);

  // 3-5. Score, export and report.
  stages.begin(3, "score",
               "the new model" + std::string(c.baseline.empty() ? "" : " and the baseline") +
                   " on the test split");
  train::ReportInputs report = score_for_report(run, dataset_dir, train_dir, c.baseline, threads);
  stages.end("score");

  stages.begin(4, "export", model_dir.string());
  const fs::path staged = dataset::temporary_sibling(model_dir.string(), "partial");
  fs::remove_all(staged);
  fs::copy(train_dir / "model", staged, fs::copy_options::recursive);
  fs::remove_all(model_dir);
  fs::rename(staged, model_dir);
  stages.end("export");

  stages.begin(5, "report", (run / "report.html").string());
  report.deploy_line = train::deploy_decision(report.model, report.baseline, c.noise);
  report.commands = {reproduce_command(c, budget_s), "xyolo report " + c.out};
  report.stage_seconds = stage_seconds(record.json["stages"]);
  train::write_report(report, (run / "report.html").string());
  stages.end("report");
  std::cout << "report: " << (run / "report.html").string() << "\nmodel: " << model_dir.string()
            << "\n"
            << report.deploy_line << "\n";
  return 0;
}

// xyolo report RUN: a retrain run (retrain.json) or a train run (run.json).
int run_report(const std::string& run_dir, int threads, bool quiet) {
  const fs::path run = fs::absolute(run_dir).lexically_normal();
  fs::path dataset_dir, train_dir;
  std::string baseline;
  double noise = kDefaultNoise;
  nlohmann::json stages = nlohmann::json::object();
  std::vector<std::string> commands = {"xyolo report " + run_dir};
  if (fs::exists(run / "retrain.json")) {
    const nlohmann::json record = read_retrain_record(run / "retrain.json");
    dataset_dir = run / "dataset", train_dir = run / "train";
    baseline = record["options"].value("baseline", "");
    noise = record["options"].value("noise", kDefaultNoise);
    stages = record["stages"];
  } else if (fs::exists(run / "run.json")) {
    std::ifstream in(run / "run.json");
    const nlohmann::json record = nlohmann::json::parse(in);
    train_dir = run;
    dataset_dir = fs::path(record.value("dataset", ""));
    if (dataset_dir.filename() == "obj.data") dataset_dir = dataset_dir.parent_path();
  } else {
    throw std::invalid_argument(
        run.string() + ": neither a retrain run (retrain.json) nor a train run (run.json)");
  }
  if (!fs::exists(train_dir / "model" / "model.json"))
    throw std::invalid_argument(run.string() +
                                ": the run has no model yet (finish it with --resume)");
  if (!quiet) std::cerr << "report: scoring on the test split of " << dataset_dir.string() << "\n";
  train::ReportInputs report = score_for_report(run, dataset_dir, train_dir, baseline, threads);
  report.deploy_line = train::deploy_decision(report.model, report.baseline, noise);
  report.commands = commands;
  report.stage_seconds = stage_seconds(stages);
  train::write_report(report, (run / "report.html").string());
  std::cout << "report: " << (run / "report.html").string() << "\n" << report.deploy_line << "\n";
  return 0;
}

}  // namespace

void add_retrain(CLI::App& app, Run& run) {
  auto c = std::make_shared<RetrainCommand>();
  CLI::App* s = app.add_subcommand(
      "retrain", "convert, train, score and report in one command inside one time budget");
  add_export_options(*s, c->input, false);
  // One seed for the whole run: the split's, and training's initialisation, order and augmentation.
  s->get_option("--seed")->description(
      "seed of the split and of training (initialisation, order, augmentation)");
  s->add_option("-o,--out", c->out, "the run folder (must not exist, unless --resume)")->required();
  s->add_option("--budget", c->budget, "wall-clock time for the whole command")
      ->capture_default_str();
  s->add_option("--iterations", c->iterations, "a fixed number of iterations instead of --budget");
  s->add_option("--resize", c->resize,
                "stretch the images to WxH as they are converted (faster training)");
  s->add_option("--size", c->size,
                "the network's input WxH (default: as xyolo train chooses it from the images)");
  s->add_option("--baseline", c->baseline,
                "the model brought from home, scored on the same test split");
  s->add_option("--network", c->network, "a member of the family (default: the default member)");
  s->add_option("--init-from", c->init_from, "start from this model (default: the shipped base)");
  s->add_flag("--from-scratch", c->from_scratch, "do not start from the shipped base");
  s->add_flag("--early-abort", c->early_abort,
              "stop a run predicted to fail, keeping its best weights");
  s->add_option("--criteria-from", c->criteria_from,
                "early-abort criteria from this known-good run (default: the base's reference "
                "fine-tune, else its own run)");
  s->add_option("--noise", c->noise, "mAP difference (fraction) the deploy line calls equal")
      ->capture_default_str();
  s->add_flag("--resume", c->resume, "continue the run in -o where it stopped");
  s->callback([c, &run] { run = [c] { return run_retrain(*c); }; });
}

void add_report(CLI::App& app, Run& run) {
  auto dir = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  auto quiet = std::make_shared<bool>(false);
  CLI::App* s = app.add_subcommand("report", "rebuild RUN/report.html of a retrain or train run");
  s->add_option("run", *dir, "the run folder")->required();
  s->add_option("--threads", *threads, "threads (0: all cores)")->capture_default_str();
  s->add_flag("--quiet", *quiet, "no progress lines");
  s->callback([=, &run] {
    run = [=] {
      return run_report(
          *dir, *threads > 0 ? *threads : int(std::max(1u, std::thread::hardware_concurrency())),
          *quiet);
    };
  });
}

}  // namespace xyolo::apps
