// The README's main job on data the project makes itself: synth -> validate -> convert -> stats ->
// show.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
