// Training runs end to end on a small synthetic dataset the project makes itself: the run folder,
// exact resumption, the budget, divergence, checkpoints of another network.
#include <sstream>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/infer/detector.h"
#include "xyolo/train/checkpoint.h"
#include "xyolo/train/trainer.h"
#include "xyolo/train/training_data.h"
#include "xyolo/train/xyolo_cfg.h"

namespace fs = std::filesystem;
using namespace xyolo;
using namespace xyolo::testing;

namespace {

// 60 synthetic scenes at 128x128 and the paper's network at that size, batch 8.
class TrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new TempDir("xyolo-trainer");
    const CommandResult synth = run_xyolo("synth -n 60 --seed 2 -o " + folder_->str("synth"));
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
    const CommandResult convert = run_xyolo("convert " + folder_->str("synth/annotations.yaml") +
                                            " --images " + folder_->str("synth/images") + " -o " +
                                            folder_->str("data") + " --resize 128x128");
    ASSERT_EQ(convert.exit_code, 0) << convert.output;
  }
  static void TearDownTestSuite() { delete folder_; }

  static std::string cfg_text(const std::string& extra_net = "") {
    train::XyoloCfgOptions o;
    o.width = o.height = 128;
    std::string text = train::xyolo_cfg(o);
    text.replace(text.find("batch=64"), 8, "batch=8");
    if (!extra_net.empty()) text.replace(text.find("[net]\n"), 6, "[net]\n" + extra_net + "\n");
    return text;
  }
  train::TrainOptions options(const std::string& out) const {
    train::TrainOptions o;
    o.dataset = folder_->str("data");
    o.cfg_text = cfg_text();
    o.out = out;
    o.iterations = 8;
    o.evaluate_every = {0, 4};
    o.checkpoint_every = {0, 2};
    o.threads = 2;
    return o;
  }
  // 16 iterations, burn-in 6 and the verdict shown (as xyolo retrain runs it) against `criteria`.
  train::TrainOptions shown_verdict_options(const std::string& out,
                                            train::Criteria criteria) const {
    train::TrainOptions o = options(out);
    o.iterations = 16;
    o.cfg_text.replace(o.cfg_text.find("burn_in=1000"), 12, "burn_in=6");
    o.show_verdict = true;
    o.criteria = criteria;
    return o;
  }
  static TempDir* folder_;
};
TempDir* TrainerTest::folder_ = nullptr;

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

nlohmann::json json_of(const fs::path& path) {
  return nlohmann::json::parse(read_text(path));
}

// The columns of loss.csv that do not depend on time: iteration, images, loss, avg_loss, lr.
std::vector<std::string> deterministic_columns(const fs::path& path) {
  std::vector<std::string> rows;
  for (const std::string& line : lines_of(path)) {
    size_t at = 0;
    for (int k = 0; k < 5 && at != std::string::npos; ++k) at = line.find(',', at + 1);
    rows.push_back(line.substr(0, at));
  }
  return rows;
}

}  // namespace

TEST_F(TrainerTest, TheRunFolderHoldsEverythingItPromises) {
  TempDir run("xyolo-run");
  const train::TrainResult r = train::train(options(run.str("r")));
  EXPECT_EQ(r.outcome, "finished");
  EXPECT_EQ(r.iterations, 8);
  const fs::path dir = run.str("r");
  for (const char* file : {"train.cfg", "run.json", "loss.csv", "chart.png", "checkpoint.bin",
                           "last.weights", "best.weights", "model/model.cfg", "model/model.weights",
                           "model/model.json", "model/obj.names"})
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  const auto rows = lines_of(dir / "loss.csv");
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows[0], "iteration,images,loss,avg_loss,lr,images_per_s,elapsed_s,map50");
  EXPECT_EQ(rows[1].substr(0, 4), "1,8,") << "iteration 1, 8 images";
  EXPECT_EQ(rows[1].back(), ',') << "no mAP between evaluations";
  EXPECT_NE(rows[4].back(), ',') << "mAP every 4 iterations";
  EXPECT_TRUE(
      dataset::validate_against_schema(json_of(dir / "run.json"), "run.schema.json").empty());
  const nlohmann::json model = json_of(dir / "model/model.json");
  EXPECT_TRUE(dataset::validate_against_schema(model, "model.schema.json").empty()) << model.dump();
  EXPECT_EQ(model["metrics"]["split"], "test");
  EXPECT_EQ(model["training"]["iterations"], 8);
  EXPECT_FALSE(cv::imread((dir / "chart.png").string()).empty());
  // The exported model runs in the runtime.
  infer::Detector detector((dir / "model/model.cfg").string(),
                           (dir / "model/model.weights").string());
  std::vector<uint8_t> grey(128 * 128 * 3, 128);
  EXPECT_NO_THROW(detector.detect(grey.data(), 128, 128));
}

TEST_F(TrainerTest, ResumeContinuesExactlyWhereTheRunStopped) {
  TempDir run("xyolo-run");
  train::train(options(run.str("straight")));

  // Stopped as Ctrl-C stops it, after some iterations, then resumed.
  std::atomic<bool> stop{false};
  train::TrainOptions o = options(run.str("pieces"));
  o.stop = &stop;
  std::thread stopper([&] {
    while (lines_of(fs::path(run.str("pieces")) / "loss.csv").size() < 4)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    stop = true;
  });
  const train::TrainResult first = train::train(o);
  stopper.join();
  EXPECT_EQ(first.outcome, "interrupted");
  EXPECT_LT(first.iterations, 8);
  train::TrainOptions resume;
  resume.out = run.str("pieces");
  resume.resume = true;
  resume.evaluate_every = {0, 4};
  resume.checkpoint_every = {0, 2};
  const train::TrainResult second = train::train(resume);
  EXPECT_EQ(second.outcome, "finished");
  EXPECT_EQ(second.iterations, 8);
  EXPECT_EQ(read_text(fs::path(run.str("pieces")) / "last.weights"),
            read_text(fs::path(run.str("straight")) / "last.weights"))
      << "same weights, byte for byte, as without the stop";
  EXPECT_EQ(read_text(fs::path(run.str("pieces")) / "model/model.weights"),
            read_text(fs::path(run.str("straight")) / "model/model.weights"))
      << "evaluated at the same iterations, so the same best weights";
  EXPECT_EQ(deterministic_columns(fs::path(run.str("pieces")) / "loss.csv"),
            deterministic_columns(fs::path(run.str("straight")) / "loss.csv"));
}

// A sweep's rungs: paused at 4 of 8 iterations (an evaluation's iteration, so that the pause
// evaluates nothing the straight run does not), then continued: the same run, byte for byte.
TEST_F(TrainerTest, StopAtPausesAndResumeContinuesTheSamePlan) {
  TempDir run("xyolo-run");
  train::train(options(run.str("straight")));
  train::TrainOptions o = options(run.str("rungs"));
  o.early_abort = true;  // the sweep's trials run with it, and leave their latest verdict
  o.stop_at = {0, 4};
  const train::TrainResult first = train::train(o);
  EXPECT_EQ(first.outcome, "paused") << first.message;
  EXPECT_EQ(first.iterations, 4);
  EXPECT_EQ(first.planned, 8) << "the plan is the whole run's";
  EXPECT_TRUE(fs::exists(fs::path(run.str("rungs")) / "model/model.json"))
      << "a paused run has its model folder as it stands";
  train::TrainOptions resume;
  resume.out = run.str("rungs");
  resume.resume = true;
  const train::TrainResult second = train::train(resume);
  EXPECT_EQ(second.outcome, "finished");
  EXPECT_EQ(second.iterations, 8);
  EXPECT_EQ(read_text(fs::path(run.str("rungs")) / "model/model.weights"),
            read_text(fs::path(run.str("straight")) / "model/model.weights"));
  EXPECT_EQ(deterministic_columns(fs::path(run.str("rungs")) / "loss.csv"),
            deterministic_columns(fs::path(run.str("straight")) / "loss.csv"));
}

// random=1 (AlexeyAB's multi-scale training) in a 120-iteration plan at 64x64: iterations 0-9 at
// the largest size (128), 10-29 at sizes drawn per block (64, 96 or 128). Paused inside a drawn
// block (15) and resumed to 30, it is the run that was not paused, byte for byte; the model stays
// the cfg's size.
TEST_F(TrainerTest, MultiScaleRunsResumeExactlyAndExportTheCfgsSize) {
  TempDir run("xyolo-run");
  const auto multi_scale_options = [&](const std::string& out, int stop_at) {
    train::TrainOptions o = options(run.str(out));
    for (size_t at; (at = o.cfg_text.find("random=0")) != std::string::npos;)
      o.cfg_text.replace(at, 8, "random=1");
    o.cfg_text.replace(o.cfg_text.find("width=128"), 9, "width=64");
    o.cfg_text.replace(o.cfg_text.find("height=128"), 10, "height=64");
    o.iterations = 120;
    o.stop_at = {0, stop_at};
    return o;
  };
  ASSERT_EQ(train::train(multi_scale_options("straight", 30)).outcome, "paused");
  ASSERT_EQ(train::train(multi_scale_options("pieces", 15)).iterations, 15);
  train::TrainOptions resume;
  resume.out = run.str("pieces");
  resume.resume = true;
  resume.stop_at = {0, 30};
  EXPECT_EQ(train::train(resume).iterations, 30);
  const fs::path straight = run.str("straight"), pieces = run.str("pieces");
  EXPECT_EQ(read_text(pieces / "last.weights"), read_text(straight / "last.weights"));
  EXPECT_EQ(deterministic_columns(pieces / "loss.csv"),
            deterministic_columns(straight / "loss.csv"));
  const nlohmann::json j = json_of(straight / "run.json");
  EXPECT_TRUE(dataset::validate_against_schema(j, "run.schema.json").empty()) << j.dump();
  EXPECT_DOUBLE_EQ(j["multi_scale"]["factor"].get<double>(), 1.4);
  EXPECT_EQ(j["multi_scale"]["largest"], nlohmann::json({128, 128}));
  const nlohmann::json model = json_of(straight / "model/model.json");
  EXPECT_EQ(model["input"]["width"], 64);
  EXPECT_EQ(model["input"]["height"], 64);
  infer::Detector detector((straight / "model/model.cfg").string(),
                           (straight / "model/model.weights").string());
  std::vector<uint8_t> grey(64 * 64 * 3, 128);
  EXPECT_NO_THROW(detector.detect(grey.data(), 64, 64));
  // The same cfg without random trains its first iteration at 64, not 128: another loss.
  train::TrainOptions plain = multi_scale_options("plain", 1);
  for (size_t at; (at = plain.cfg_text.find("random=1")) != std::string::npos;)
    plain.cfg_text.replace(at, 8, "random=0");
  train::train(plain);
  EXPECT_NE(deterministic_columns(fs::path(run.str("plain")) / "loss.csv")[1],
            deterministic_columns(straight / "loss.csv")[1]);
}

TEST_F(TrainerTest, ABudgetIsPlannedAndKept) {
  TempDir run("xyolo-run");
  train::TrainOptions o = options(run.str("r"));
  o.iterations = 0;
  o.budget_s = 12;
  o.evaluate_every = {2, 0};  // re-planned at each evaluation
  const auto start = std::chrono::steady_clock::now();
  const train::TrainResult r = train::train(o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.outcome == "finished" || r.outcome == "budget") << r.outcome;
  EXPECT_LT(seconds, 12 + 4) << "data loading and the final export included";
  EXPECT_GT(r.iterations, 5);
  const nlohmann::json j = json_of(fs::path(run.str("r")) / "run.json");
  const int planned = j["planned_iterations"];
  EXPECT_GE(planned, r.iterations);
  EXPECT_NEAR(r.iterations, planned, planned * 0.35 + 2) << "the plan fits the budget";
  // A sixth of the plan in force when burn-in ended, but never under 100 iterations (the rule
  // itself: Schedule tests); on this shared machine the plan can shrink afterwards, keeping the
  // burn-in that ran.
  EXPECT_LE(j["burn_in"].get<int>(), std::max(planned / 4, 100));
  EXPECT_LE(j["burn_in"].get<int>(), std::max(r.iterations, 100));
  // Each step at its share of the final plan, unless taken before the plan last changed (re-plans
  // run until the last step; a step taken stays where it was).
  const auto steps = j["steps"].get<std::vector<int>>();
  ASSERT_EQ(steps.size(), 2u);
  const double shares[] = {0.8, 0.9};
  for (int k = 0; k < 2; ++k)
    EXPECT_TRUE(std::abs(steps[k] - shares[k] * planned) <= 1 || steps[k] <= r.iterations)
        << "step " << k << " at " << steps[k] << " of " << planned;
  EXPECT_LE(steps[0], steps[1]);
}

TEST_F(TrainerTest, ADivergingLossStopsAtOnceWithADiagnosis) {
  TempDir run("xyolo-run");
  train::TrainOptions o = options(run.str("r"));
  o.cfg_text = cfg_text("learning_rate=1000\nburn_in=0");
  o.cfg_text.replace(o.cfg_text.find("learning_rate=0.001"), 19, "");
  o.cfg_text.replace(o.cfg_text.find("burn_in=1000"), 12, "");
  o.iterations = 50;
  const std::string message = message_of<train::TrainingDiverged>([&] { train::train(o); });
  EXPECT_NE(message.find("learning rate"), std::string::npos) << message;
  EXPECT_NE(message.find("labels"), std::string::npos) << message;
}

TEST_F(TrainerTest, ANonEmptyFolderIsNotOverwritten) {
  TempDir run("xyolo-run");
  write_text(run.path() / "r" / "notes.txt", "mine");
  const std::string message =
      message_of<std::runtime_error>([&] { train::train(options(run.str("r"))); });
  EXPECT_NE(message.find("--resume"), std::string::npos) << message;
  EXPECT_EQ(read_text(run.path() / "r" / "notes.txt"), "mine");
}

TEST_F(TrainerTest, ACheckpointOfAnotherNetworkIsRefused) {
  TempDir run("xyolo-run");
  train::train(options(run.str("r")));
  train::XyoloCfgOptions three;
  three.classes = 3;
  infer::Network other = infer::Network::from_cfg(infer::parse_cfg(train::xyolo_cfg(three), "x"));
  train::Engine engine(other, 1);
  const std::string message = message_of<std::runtime_error>(
      [&] { train::load_checkpoint(run.str("r/checkpoint.bin"), engine); });
  EXPECT_NE(message.find("another network"), std::string::npos) << message;
}

TEST_F(TrainerTest, TheEarlyAbortStopsAFailingRunAfterBurnInOnly) {
  TempDir run("xyolo-run");
  train::TrainOptions o = options(run.str("r"));
  o.iterations = 40;
  o.cfg_text.replace(o.cfg_text.find("burn_in=1000"), 12, "burn_in=6");  // burn-in: 6 iterations
  o.early_abort = true;
  o.criteria = {1e-3, 1e-3};  // out of reach: the verdict must be abort
  o.criteria_source = "--criteria";
  const train::TrainResult r = train::train(o);
  EXPECT_EQ(r.outcome, "aborted");
  EXPECT_EQ(r.iterations, 8) << "the first evaluation after burn-in (every 4 iterations)";
  const fs::path dir = run.str("r");
  const nlohmann::json verdict = json_of(dir / "verdict.json");
  EXPECT_EQ(verdict["verdict"], "abort");
  EXPECT_GT(verdict["iterations_seen"].get<int>(), 6) << "never during burn-in";
  EXPECT_EQ(verdict["criteria"]["source"], "--criteria");
  EXPECT_EQ(verdict["planned"], 40);
  EXPECT_TRUE(dataset::validate_against_schema(verdict, "verdict.schema.json").empty()) << verdict;
  EXPECT_FALSE(cv::imread((dir / "loss-check.png").string()).empty());
  EXPECT_TRUE(fs::exists(dir / "model/model.json")) << "an aborted run still leaves its model";
  EXPECT_NE(r.message.find("early abort"), std::string::npos) << r.message;
}

// show_verdict (xyolo retrain): the same abort verdict is judged and shown, and the run goes on.
TEST_F(TrainerTest, AShownVerdictDoesNotStopTheRun) {
  TempDir run("xyolo-run");
  train::TrainOptions o = shown_verdict_options(run.str("r"), {1e-3, 1e-3});
  std::ostringstream progress;
  o.progress = &progress;
  const train::TrainResult r = train::train(o);
  EXPECT_EQ(r.outcome, "finished");
  EXPECT_EQ(r.iterations, 16);
  const nlohmann::json verdict = json_of(fs::path(run.str("r")) / "verdict.json");
  EXPECT_EQ(verdict["verdict"], "abort");
  EXPECT_GT(verdict["iterations_seen"].get<int>(), 12) << "the latest judgement, not the first";
  EXPECT_NE(progress.str().find("verdict abort"), std::string::npos) << progress.str();
}

// A shown verdict's criteria are kept in run.json, marked as not stopping the run, and a resumed
// run that is not given any judges by them (retrain --resume gives none).
TEST_F(TrainerTest, AResumedRunKeepsItsShownVerdictsCriteria) {
  TempDir run("xyolo-run");
  train::TrainOptions o = shown_verdict_options(run.str("r"), {1e-3, 2e-3});
  o.criteria_source = "a test's";
  o.stop_at = {0, 8};
  ASSERT_EQ(train::train(o).outcome, "paused");
  const fs::path dir = run.str("r");
  const nlohmann::json j = json_of(dir / "run.json");
  EXPECT_EQ(j["early_abort"]["stops"], false);
  EXPECT_DOUBLE_EQ(j["early_abort"]["final"].get<double>(), 2e-3);
  EXPECT_TRUE(dataset::validate_against_schema(j, "run.schema.json").empty()) << j.dump();
  fs::remove(dir / "verdict.json");
  train::TrainOptions resume;
  resume.out = dir.string();
  resume.resume = true;
  resume.show_verdict = true;
  EXPECT_EQ(train::train(resume).outcome, "finished");
  const nlohmann::json verdict = json_of(dir / "verdict.json");
  EXPECT_DOUBLE_EQ(verdict["criteria"]["final"].get<double>(), 2e-3) << verdict.dump();
  EXPECT_EQ(verdict["criteria"]["source"], "a test's");
}

TEST_F(TrainerTest, AValidationMapStuckAtZeroAbortsWhereTheLossCannotTell) {
  TempDir run("xyolo-run");
  train::TrainOptions o = options(run.str("r"));
  o.iterations = 40;
  o.cfg_text.replace(o.cfg_text.find("burn_in=1000"), 12, "burn_in=6");
  o.early_abort = true;
  o.criteria = {1e9, 1e9};  // the loss passes: only the mAP can abort
  const train::TrainResult r = train::train(o);
  ASSERT_EQ(r.outcome, "aborted") << r.message;
  // After burn-in (6), two evaluations below 0.1%, and at least a third of the plan (13).
  EXPECT_EQ(r.iterations, 16);
  const nlohmann::json verdict = json_of(fs::path(run.str("r")) / "verdict.json");
  EXPECT_NE(verdict["reason"].get<std::string>().find("mAP"), std::string::npos) << verdict;
}

// The validation and test images are scored as `xyolo eval` reads them: decoded at their own size
// (the detector stretches them), truths in their pixels; a run's scores are then eval's.
TEST(TrainingData, EvaluationImagesKeepTheirOwnSize) {
  TempDir dir("xyolo-training-data");
  ASSERT_EQ(
      run_xyolo("synth -n 20 --seed 5 --size 320x240 --quiet -o " + dir.str("synth")).exit_code, 0);
  ASSERT_EQ(run_xyolo("convert " + dir.str("synth/annotations.yaml") + " --images " +
                      dir.str("synth/images") + " -o " + dir.str("data") + " --quiet")
                .exit_code,
            0);
  train::TrainingDataOptions o;
  o.validation_fraction = 0.2;
  const train::TrainingData data = train::load_training_data(dir.str("data"), o);
  ASSERT_FALSE(data.test.empty());
  ASSERT_FALSE(data.validation.empty());
  for (const auto* images : {&data.test, &data.validation})
    for (const train::EvalImage& image : *images) {
      EXPECT_EQ(image.width, 320) << image.name;
      EXPECT_EQ(image.height, 240) << image.name;
      EXPECT_EQ(train::rgb_pixels(image).size(), size_t(320) * 240 * 3) << image.name;
      for (const auto& t : image.truths) {
        EXPECT_LE(t.box.x2, 320.f + 1e-3f) << image.name;
        EXPECT_LE(t.box.y2, 240.f + 1e-3f) << image.name;
      }
    }
  size_t truths = 0;
  for (const auto& image : data.test) truths += image.truths.size();
  EXPECT_GT(truths, 0u);
}
