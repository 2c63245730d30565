// info, detect, eval and bench on a model folder (random weights) and a converted synthetic
// dataset.
#include <algorithm>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "infer_support.h"
#include "test_support.h"
#include "xyolo/dataset/readers.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

namespace {

// model.cfg, model.weights (random, sane batch-norm statistics) and model.json in dir/model.
void write_model(const TempDir& dir) {
  write_text(dir.path() / "model/model.cfg", xyolo_cfg_text(false));
  auto net = xyolo::infer::Network::from_cfg_file(dir.str("model/model.cfg"));
  randomize(net, 21);
  net.save_weights(dir.str("model/model.weights"));
  const nlohmann::json manifest = {
      {"version", 1},
      {"cfg", "model.cfg"},
      {"weights", "model.weights"},
      {"weights_sha256", xyolo::dataset::sha256_file(dir.str("model/model.weights"))},
      {"classes", {"ball", "goalpost"}},
      {"input", {{"width", 256}, {"height", 256}}},
      {"thresholds", {{"confidence", .25}, {"nms", .45}}}};
  write_text(dir.path() / "model/model.json", manifest.dump(2));
}

}  // namespace

TEST(RuntimeCommands, InfoDetectEvalBench) {
  TempDir dir{"xyolo-runtime"};
  write_model(dir);
  CommandResult r = run_xyolo("info '" + dir.str("model") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("parameters: 138848 (555412 bytes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xnor 128 3x3/1"), std::string::npos) << r.output;

  ASSERT_EQ(run_xyolo("synth -n 12 --size 320x240 -o '" + dir.str("synth") + "' --quiet").exit_code,
            0);
  ASSERT_EQ(run_xyolo("convert '" + dir.str("synth/annotations.yaml") + "' --images '" +
                      dir.str("synth/images") + "' -o '" + dir.str("ds") +
                      "' --test-fraction 0.5 --quiet")
                .exit_code,
            0);
  const std::string image = dir.str("synth/images/9000-synth_00000.jpg");
  r = run_xyolo("detect '" + dir.str("model") + "' '" + image + "' --json --thresh 0 --nms 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto line = nlohmann::json::parse(r.output.substr(0, r.output.find('\n')));
  EXPECT_EQ(line["image"], image);
  EXPECT_EQ(line["width"], 320);
  EXPECT_EQ(line["height"], 240);
  EXPECT_EQ(line["detections"].size(), size_t(2 * 3 * (8 * 8 + 16 * 16)))
      << "thresh 0, nms 1: every anchor of every cell, one entry per class";
  EXPECT_EQ(line["detections"][0]["box"].size(), 4u);
  const std::string images = "'" + image + "' '" + dir.str("synth/images/9001-synth_00001.jpg") +
                             "' '" + dir.str("synth/images/9002-synth_00002.jpg") + "'";
  const CommandResult one_thread =
      run_xyolo("detect '" + dir.str("model") + "' " + images + " --json");
  const CommandResult two_threads =
      run_xyolo("detect '" + dir.str("model") + "' " + images + " --json --threads 2");
  ASSERT_EQ(one_thread.exit_code, 0) << one_thread.output;
  EXPECT_EQ(two_threads.output, one_thread.output)
      << "threads change neither results nor their order";
  EXPECT_EQ(std::count(one_thread.output.begin(), one_thread.output.end(), '\n'), 3);
  r = run_xyolo("detect --cfg '" + dir.str("model/model.cfg") + "' --weights '" +
                dir.str("model/model.weights") + "' '" + image + "' -o '" + dir.str("drawn") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir.path() / "drawn/9000-synth_00000.png"));

  r = run_xyolo("eval '" + dir.str("model") + "' '" + dir.str("ds") +
                "' --json --quiet --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto eval = nlohmann::json::parse(r.output);
  EXPECT_GE(eval["map50"].get<double>(), 0);
  EXPECT_LT(eval["map50"].get<double>(), .2) << "random weights detect next to nothing";
  EXPECT_EQ(eval["per_class"].size(), 2u);
  EXPECT_EQ(eval["per_class"][0]["name"], "ball");

  r = run_xyolo("bench '" + dir.str("model") + "' --json --runs 5 --warmup 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto bench = nlohmann::json::parse(r.output);
  EXPECT_GT(bench["ms_per_frame"].get<double>(), 0);
  EXPECT_EQ(bench["threads"], 1);
  EXPECT_TRUE(bench["kernel"] == "reference" || bench["kernel"] == "avx2" ||
              bench["kernel"] == "avx512");
}

TEST(RuntimeCommands, BadModelsAreOneLineErrors) {
  TempDir dir{"xyolo-runtime"};
  write_model(dir);
  write_text(dir.path() / "model/model.weights", "xx");
  CommandResult r = run_xyolo("info '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("sha256"), std::string::npos) << r.output;
  write_text(dir.path() / "model/model.json", "{\"version\": 1}");
  r = run_xyolo("bench '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("not a model manifest"), std::string::npos) << r.output;
  fs::remove(dir.path() / "model/model.json");
  r = run_xyolo("bench '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("weights header cut short"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
}

// Issue 19: a manifest copied from elsewhere cannot point us at files outside its folder.
TEST(RuntimeCommands, AManifestNamesOnlyFilesBesideIt) {
  TempDir dir{"xyolo-runtime"};
  write_model(dir);
  fs::copy_file(dir.path() / "model/model.cfg", dir.path() / "elsewhere.cfg");
  nlohmann::json manifest = nlohmann::json::parse(read_text(dir.path() / "model/model.json"));
  manifest["cfg"] = "../elsewhere.cfg";
  write_text(dir.path() / "model/model.json", manifest.dump(2));
  CommandResult r = run_xyolo("info '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("model.json: cfg '../elsewhere.cfg' lies outside the model's folder"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  manifest["cfg"] = dir.str("elsewhere.cfg");  // absolute
  write_text(dir.path() / "model/model.json", manifest.dump(2));
  r = run_xyolo("info '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("lies outside the model's folder"), std::string::npos) << r.output;
  write_text(dir.path() / "model/model.json", "{\"version\": 1e999}");  // found by the fuzzer
  r = run_xyolo("info '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("model.json: not JSON: "), std::string::npos) << r.output;
  manifest["cfg"] = "./sub/../model.cfg";  // inside, by another name
  write_text(dir.path() / "model/model.json", manifest.dump(2));
  r = run_xyolo("info '" + dir.str("model") + "'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(RuntimeCommands, TheRobotExampleAgreesWithXyoloDetect) {
  TempDir dir{"xyolo-example"};
  write_model(dir);
  ASSERT_EQ(run_xyolo("synth -n 1 --size 256x256 -o '" + dir.str("synth") + "' --quiet").exit_code,
            0);
  const cv::Mat frame = cv::imread(dir.str("synth/images/9000-synth_00000.jpg"));
  ASSERT_TRUE(cv::imwrite(dir.str("frame.ppm"), frame));
  const CommandResult example =
      run_shell(std::string("'") + XYOLO_EXAMPLE_BINARY + "' '" + dir.str("model/model.cfg") +
                "' '" + dir.str("model/model.weights") + "' '" + dir.str("frame.ppm") + "'");
  ASSERT_EQ(example.exit_code, 0) << example.output;
  const CommandResult detect =
      run_xyolo("detect '" + dir.str("model") + "' '" + dir.str("frame.ppm") + "' --json");
  ASSERT_EQ(detect.exit_code, 0) << detect.output;
  const auto json = nlohmann::json::parse(detect.output);
  const size_t lines = size_t(std::count(example.output.begin(), example.output.end(), '\n'));
  EXPECT_EQ(lines, json["detections"].size()) << example.output;
  EXPECT_GT(lines, 0u) << "random weights detect something at 0.25";
  const CommandResult bad = run_shell(std::string("'") + XYOLO_EXAMPLE_BINARY +
                                      "' a.cfg b.weights '" + dir.str("frame.ppm") + "'");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("a.cfg: cannot open cfg"), std::string::npos) << bad.output;
}

// The shipped base models (scripts/make-base-models.sh): each manifest passes its schema and its
// weights' sha256 (xyolo info reads it through both), names its data with their licences, and is
// a member of the family for 2 classes, so that `xyolo train` can start from it.
TEST(RuntimeCommands, TheShippedBaseModelsLoad) {
  const fs::path models = fs::path(source_dir()) / "examples/models";
  ASSERT_TRUE(fs::exists(models / "xyolo-float/model.json")) << "the default member's base";
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(models)) {
    const CommandResult info = run_xyolo("info " + entry.path().string());
    EXPECT_EQ(info.exit_code, 0) << entry.path() << ": " << info.output;
    const nlohmann::json m = nlohmann::json::parse(read_text(entry.path() / "model.json"));
    EXPECT_EQ(m["classes"], nlohmann::json({"ball", "goalpost"})) << entry.path();
    ASSERT_TRUE(m.contains("provenance")) << entry.path();
    for (const auto& data : m["provenance"]["data"])
      EXPECT_FALSE(data["licence"].get<std::string>().empty()) << entry.path();
    EXPECT_TRUE(fs::exists(entry.path() / "loss.csv")) << "for --criteria-from: " << entry.path();
    EXPECT_TRUE(fs::exists(entry.path() / "run.json")) << "the curve's burn-in: " << entry.path();
    ++checked;
  }
  EXPECT_GE(checked, 1);
}
