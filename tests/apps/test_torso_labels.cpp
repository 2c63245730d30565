// The real TORSO-21 sample, labels only (its images are not available): `validate --no-images` and
// `convert --no-images` give the committed totals of the goal-post foot rule.
#include <algorithm>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

using namespace xyolo::testing;

TEST(TorsoLabels, ValidateAndLabelOnlyConvert) {
  XYOLO_REQUIRE_SHARED_DATA(path, "torso21/annotations-500.yaml");
  TempDir dir{"xyolo-torso"};
  CommandResult r = run_xyolo("validate '" + path + "' --no-images --strict --report '" +
                              dir.str("report.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("500 images, 3835 annotations -> 326 ball, 401 goalpost"),
            std::string::npos)
      << r.output;
  r = run_xyolo("convert '" + path + "' --no-images -o '" + dir.str("ds") + "' --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto dataset = nlohmann::json::parse(read_text(dir.path() / "ds/dataset.json"));
  EXPECT_EQ(dataset["counts"]["goalpost_foot_not_visible"], 6);
  EXPECT_EQ(dataset["counts"]["negatives"], 108);
  const auto train = dataset["train"]["boxes"], test = dataset["test"]["boxes"];
  EXPECT_EQ(train[0].get<int>() + test[0].get<int>(), 326);
  EXPECT_EQ(train[1].get<int>() + test[1].get<int>(), 401);
  EXPECT_EQ(read_text(dir.path() / "ds/labels/1028-img00691.txt"),
            "1 0.196774 0.510417 0.038710 0.050000\n0 0.445968 0.479167 0.050000 0.062500\n");
  EXPECT_EQ(dataset["split"]["group_by"], "auto");
  for (const auto& group : dataset["split"]["groups"]) {
    const std::string name = group["name"];
    EXPECT_TRUE(std::all_of(name.begin(), name.end(), ::isdigit))
        << "TORSO groups are imageset ids: " << name;
  }
}
