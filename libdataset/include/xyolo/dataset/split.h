// Train/test split by groups of near-identical frames, seeded and reproducible.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace xyolo::dataset {

struct SplitOptions {
  double test_fraction = 0.1;
  uint64_t seed = 1;
  // "auto": the imageset where the export knows it, else the file name without its frame counter
  // (a trailing number, and a camera word after it: "marvin_ball0013", "rec_0042_upper"), cut to
  // its first two '_'/'-' separated fields (robocup_ml: DATE_ROBOT, a recording session);
  // "imageset"; "none" (each image its own group); "regex:PATTERN" (the first capture group, else
  // the whole match).
  std::string group_by = "auto";
  double large_group_warning = 0.3;  // warn when one group holds more than this share of the images
};

struct SplitGroup {
  std::string name;
  int images = 0;
  bool test = false;
};

struct Split {
  std::vector<int> train;  // indices into the images given
  std::vector<int> test;
  std::vector<SplitGroup> groups;  // sorted by name
  std::vector<std::string> warnings;
};

// The group an image belongs to under options.group_by. Throws std::invalid_argument for a bad
// group_by or regex.
std::string group_of(const std::string& image_name, const std::string& imageset,
                     const SplitOptions& options);

// Splits whole groups: groups are shuffled with the seed (mt19937_64, so the same on every
// platform) and taken into the test side while that brings its size closer to
// test_fraction * images. Each side gets at least one group when there are two or more.
Split split_by_groups(const std::vector<std::string>& groups, const SplitOptions& options);

}  // namespace xyolo::dataset
