// The report's decisions (issue 15): which model to deploy, and each class's threshold.
#include <gtest/gtest.h>

#include "xyolo/train/report.h"

using namespace xyolo::train;

namespace {

ScoredModel with_map(const std::string& label, double map) {
  ScoredModel m;
  m.label = label;
  m.score.evaluation.map = map;
  return m;
}

}  // namespace

TEST(Report, TheDeployLineNamesTheBetterModelAndTheNoise) {
  const ScoredModel fresh = with_map("new model", 0.62);
  EXPECT_EQ(deploy_decision(fresh, std::nullopt, 0.04),
            "deploy the new model: test mAP@0.5 62.0% (no baseline given)");
  EXPECT_EQ(deploy_decision(fresh, with_map("baseline old", 0.50), 0.04),
            "deploy the new model: test mAP@0.5 62.0% against 50.0% for the baseline old");
  EXPECT_EQ(deploy_decision(fresh, with_map("baseline old", 0.70), 0.04),
            "deploy the baseline old: test mAP@0.5 70.0% against 62.0% for the new model");
  const std::string close = deploy_decision(fresh, with_map("baseline old", 0.60), 0.04);
  EXPECT_EQ(close.rfind("deploy the new model: test mAP@0.5 62.0% against 60.0%", 0), 0u) << close;
  EXPECT_NE(close.find("within the noise of 4.0%"), std::string::npos) << close;
}

TEST(Report, EachClassGetsItsBestF1Threshold) {
  xyolo::infer::Evaluation e;
  e.per_class.resize(2);
  e.per_class[0].name = "ball";
  e.per_class[0].curve = {{.9f, 1, .2}, {.5f, .8, .8}, {.1f, .3, 1}};
  e.per_class[1].name = "goalpost";
  const std::vector<ClassThreshold> t = recommended_thresholds(e);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_FLOAT_EQ(t[0].point.confidence, .5f);
  EXPECT_NEAR(t[0].f1, .8, 1e-12);
  EXPECT_EQ(t[1].name, "goalpost");
  EXPECT_EQ(t[1].f1, 0) << "no detections: no threshold";
}
