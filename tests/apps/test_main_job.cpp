// The README's main job on data the project makes itself: synth -> validate -> convert -> stats ->
// show, augment, and scripts/demo.sh end to end (training included).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

TEST(MainJob, SynthValidateConvertStatsShow) {
  TempDir dir{"xyolo-main-job"};
  const std::string synth = dir.str("synth"), dataset = dir.str("dataset");
  CommandResult r = run_xyolo("synth -n 40 --size 320x240 --seed 3 -o '" + synth + "' --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_xyolo("validate '" + synth + "/annotations.yaml' --images '" + synth +
                "/images' --strict --quiet --report '" + dir.str("report.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(read_text(dir.path() / "report.json"));
  EXPECT_TRUE(
      xyolo::dataset::validate_against_schema(report, "validation-report.schema.json").empty());
  EXPECT_EQ(report["counts"]["images"], 40);
  EXPECT_TRUE(report["ok"].get<bool>());

  r = run_xyolo("convert '" + synth + "/annotations.yaml' --images '" + synth + "/images' -o '" +
                dataset + "' --resize 256x256 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("train: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(test)"), std::string::npos) << "groups on the test side are reported:\n"
                                                        << r.output;

  r = run_xyolo("stats '" + dataset + "' --png '" + dir.str("stats.png") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("40 images"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("goalpost"), std::string::npos) << r.output;
  EXPECT_GT(fs::file_size(dir.path() / "stats.png"), 1000u);

  r = run_xyolo("show '" + dataset + "' -o '" + dir.str("show") + "' --limit 5 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir.path() / "show/contact-sheet.png"));
  int drawn = 0;
  for (const auto& entry : fs::directory_iterator(dir.path() / "show"))
    drawn += entry.path().extension() == ".jpg";
  EXPECT_EQ(drawn, 5);
}

// synth --size: WxH of at least 32x32, nothing after it; a bad one is one line, nothing written.
TEST(MainJob, SynthSizeIsChecked) {
  TempDir dir{"xyolo-synth-size"};
  for (const std::string bad : {"320x240junk", "16x240", "320"}) {
    const CommandResult r = run_xyolo("synth -n 2 --size " + bad + " -o '" + dir.str("s") + "'");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("--size " + bad + ": expected W"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir.path() / "s")) << bad;
  }
}

TEST(MainJob, AugmentCopiesAndPreview) {
  TempDir dir{"xyolo-augment"};
  ASSERT_EQ(run_xyolo("synth -n 10 --size 320x240 -o '" + dir.str("s") + "' --quiet").exit_code, 0);
  ASSERT_EQ(
      run_xyolo("convert '" + dir.str("s/annotations.yaml") + "' --images '" + dir.str("s/images") +
                "' -o '" + dir.str("ds") + "' --test-fraction 0.2 --quiet")
          .exit_code,
      0);
  const std::string train_list = read_text(dir.path() / "ds/train.txt");
  const long train = std::count(train_list.begin(), train_list.end(), '\n');
  CommandResult r =
      run_xyolo("augment '" + dir.str("ds") + "' -o '" + dir.str("aug") + "' --copies 2 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string listed = read_text(dir.path() / "aug/train.txt");
  EXPECT_EQ(std::count(listed.begin(), listed.end(), '\n'), 2 * train);
  EXPECT_EQ(read_text(dir.path() / "aug/test.txt").size() > 0, true);
  EXPECT_EQ(read_text(dir.path() / "ds/test.txt"), read_text(dir.path() / "aug/test.txt"))
      << "test images untouched";
  const cv::Mat copy = cv::imread(dir.str("aug/images/9000-synth_00000_aug1.jpg"));
  EXPECT_EQ(copy.size(), cv::Size(256, 256));
  // The same seed gives the same copies.
  ASSERT_EQ(
      run_xyolo("augment '" + dir.str("ds") + "' -o '" + dir.str("aug2") + "' --copies 2 --quiet")
          .exit_code,
      0);
  EXPECT_TRUE(read_text(dir.path() / "aug/images/9000-synth_00000_aug1.txt") ==
              read_text(dir.path() / "aug2/images/9000-synth_00000_aug1.txt"));
  r = run_xyolo("augment '" + dir.str("ds") + "' --preview -o '" + dir.str("p.png") +
                "' --rows 2 --columns 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat preview = cv::imread(dir.str("p.png"));
  EXPECT_EQ(preview.cols, 3 * 256);
  // With mosaics on, the last column shows one; the other columns are as without.
  for (const char* config : {"light", "light-mosaic"})
    ASSERT_EQ(run_xyolo("augment '" + dir.str("ds") + "' --preview -o '" + dir.str(config) +
                        ".png' --rows 2 --columns 3 --config '" + source_dir() +
                        "/examples/augment-" + config + ".yaml'")
                  .exit_code,
              0);
  const cv::Mat light = cv::imread(dir.str("light.png")),
                mosaic = cv::imread(dir.str("light-mosaic.png"));
  ASSERT_EQ(mosaic.size(), light.size());
  EXPECT_EQ(cv::norm(mosaic.colRange(0, 2 * 256), light.colRange(0, 2 * 256)), 0);
  EXPECT_GT(cv::norm(mosaic.colRange(2 * 256, 3 * 256), light.colRange(2 * 256, 3 * 256)), 0);
  write_text(dir.path() / "bad.yaml", "shadows:\n  probablity: 1\n");
  r = run_xyolo("augment '" + dir.str("ds") + "' -o '" + dir.str("aug3") + "' --config '" +
                dir.str("bad.yaml") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(dir.str("bad.yaml") + ":2: at shadows.probablity: unknown key"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir.path() / "aug3"));
}

// The README's first command, scripts/demo.sh, on this build's binary with a 20-second budget:
// `xyolo retrain`'s dataset, model and report, pictures, `xyolo eval`'s score and detections drawn.
TEST(MainJob, TheDemoScriptRunsEndToEnd) {
  TempDir dir{"xyolo-demo"};
  const CommandResult r =
      run_shell("cd '" + source_dir() + "' && XYOLO_BIN='" XYOLO_BINARY "' XYOLO_DEMO_OUT='" +
                dir.str() + "' XYOLO_DEMO_BUDGET=20s bash scripts/demo.sh");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("mAP@0.5 = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("deploy the new model"), std::string::npos) << r.output;
  for (const char* file :
       {"retrain/dataset/obj.data", "show/contact-sheet.png", "dataset-stats.png",
        "retrain/model/model.json", "retrain/train/chart.png", "retrain/report.html"})
    EXPECT_TRUE(fs::exists(dir.path() / file)) << file;
  int drawn = 0;
  for (const auto& entry : fs::directory_iterator(dir.path() / "detections")) drawn += 1;
  EXPECT_EQ(drawn, 4);
}
