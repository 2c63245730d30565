#include <set>

#include <gtest/gtest.h>

#include "xyolo/dataset/split.h"

using namespace xyolo::dataset;

TEST(SplitGroups, DefaultGroupIsImagesetElseFirstTwoFields) {
  const SplitOptions options;
  EXPECT_EQ(group_of("20190606_r2_cam0_20190606_204236.jpg", "", options), "20190606_r2");
  EXPECT_EQ(group_of("20190606_r2_cam1_20190606_204236.jpg", "", options), "20190606_r2")
      << "cam0 and cam1 of one robot at one moment are one group";
  EXPECT_EQ(group_of("sub/a-b-c.png", "", options), "a-b");
  EXPECT_EQ(group_of("1028-img00691.png", "1028", options), "1028");
  EXPECT_EQ(group_of("plain.png", "", options), "plain");
  // Frame counters are not part of the recording: another team's ROBOT_RECORDINGNNNN frames.
  EXPECT_EQ(group_of("marvin_ball0013.png", "", options), "marvin_ball");
  EXPECT_EQ(group_of("imgs/marvin_ball0014.png", "", options), "marvin_ball");
  EXPECT_EQ(group_of("rec_0042_upper.png", "", options), "rec");
  EXPECT_EQ(group_of("rec_0043_lower.png", "", options), "rec");
  EXPECT_EQ(group_of("1028-img00691.png", "", options), "1028-img");
  EXPECT_EQ(group_of("0017.png", "", options), "0017") << "a name that is all counter stays";
  SplitOptions by_regex;
  by_regex.group_by = "regex:_(r[0-9]+)_";
  EXPECT_EQ(group_of("20190606_r2_cam0.jpg", "", by_regex), "r2");
  by_regex.group_by = "regex:^[0-9]{4}";
  EXPECT_EQ(group_of("20190606_r2_cam0.jpg", "", by_regex), "2019");
  EXPECT_THROW(group_of("x.jpg", "", by_regex), std::invalid_argument);
  by_regex.group_by = "regex:(";
  EXPECT_THROW(group_of("x.jpg", "", by_regex), std::invalid_argument);
  SplitOptions none;
  none.group_by = "none";
  EXPECT_EQ(group_of("a_b_c.jpg", "set", none), "a_b_c.jpg");
  SplitOptions imageset;
  imageset.group_by = "imageset";
  EXPECT_THROW(group_of("a_b_c.jpg", "", imageset), std::invalid_argument);
  SplitOptions bad;
  bad.group_by = "camera";
  EXPECT_THROW(group_of("a.jpg", "", bad), std::invalid_argument);
}

TEST(SplitGroups, SeededWholeGroupsNearTheFraction) {
  std::vector<std::string> groups;
  for (int g = 0; g < 40; ++g)
    for (int k = 0; k < 5 + g % 7; ++k) groups.push_back("g" + std::to_string(g));
  SplitOptions options;
  options.seed = 7;
  const Split a = split_by_groups(groups, options);
  const Split b = split_by_groups(groups, options);
  EXPECT_EQ(a.test, b.test) << "same seed, same split";
  EXPECT_EQ(a.train.size() + a.test.size(), groups.size());
  std::set<std::string> train_groups, test_groups;
  for (int i : a.train) train_groups.insert(groups[i]);
  for (int i : a.test) test_groups.insert(groups[i]);
  for (const auto& g : test_groups)
    EXPECT_EQ(train_groups.count(g), 0u) << g << " is on both sides";
  EXPECT_NEAR(double(a.test.size()) / groups.size(), 0.1, 0.03);
  options.seed = 8;
  EXPECT_NE(split_by_groups(groups, options).test, a.test) << "another seed, another split";
  EXPECT_TRUE(a.warnings.empty());
}

TEST(SplitGroups, WarnsAboutLargeAndSingleGroups) {
  std::vector<std::string> groups(40, "big");
  for (int i = 0; i < 10; ++i) groups.insert(groups.end(), 2, "small" + std::to_string(i));
  const Split split = split_by_groups(groups, {});
  ASSERT_EQ(split.warnings.size(), 1u);
  EXPECT_NE(split.warnings[0].find("group 'big' holds 40 of 60 images"), std::string::npos);
  EXPECT_FALSE(split.test.empty());
  const Split one = split_by_groups(std::vector<std::string>(10, "only"), {});
  EXPECT_TRUE(one.test.empty());
  ASSERT_EQ(one.warnings.size(), 1u);
  EXPECT_NE(one.warnings[0].find("one group"), std::string::npos);
  SplitOptions bad;
  bad.test_fraction = 1.5;
  EXPECT_THROW(split_by_groups(groups, bad), std::invalid_argument);
}

// Groups of one frame each (a naming rule the automatic grouping does not know) let frames of one
// recording fall on both sides of the split: say so, and how to group instead.
TEST(SplitGroups, WarnsWhenTheGroupsLookLikeFrames) {
  std::vector<std::string> groups;
  for (int i = 0; i < 30; ++i) groups.push_back("frame" + std::to_string(i) + "_of_a_recording");
  groups.insert(groups.end(), 5, "a_session");
  const Split split = split_by_groups(groups, {});
  ASSERT_EQ(split.warnings.size(), 1u);
  EXPECT_NE(split.warnings[0].find("30 of 31 groups hold a single image"), std::string::npos);
  EXPECT_NE(split.warnings[0].find("--group-by"), std::string::npos);
  std::vector<std::string> sessions;
  for (int i = 0; i < 30; ++i) sessions.insert(sessions.end(), 3, "session" + std::to_string(i));
  EXPECT_TRUE(split_by_groups(sessions, {}).warnings.empty());
}
