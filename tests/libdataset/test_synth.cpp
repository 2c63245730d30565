#include <filesystem>

#include <gtest/gtest.h>

#include "test_support.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/synth.h"

namespace fs = std::filesystem;
using namespace xyolo::dataset;
using namespace xyolo::testing;

TEST(Synth, SameSeedSameFilesAndTheExportConvertsCleanly) {
  TempDir dir;
  SynthOptions options;
  options.count = 24;
  options.width = 160;
  options.height = 120;
  const FlatSceneRenderer renderer(options.width, options.height);
  write_synthetic_export(dir.str("a"), options, renderer);
  options.threads = 1;
  write_synthetic_export(dir.str("b"), options, renderer);
  options.seed = 2;
  write_synthetic_export(dir.str("c"), options, renderer);
  EXPECT_EQ(read_text(dir.path() / "a/annotations.yaml"),
            read_text(dir.path() / "b/annotations.yaml"));
  for (const char* image : {"images/9003-synth_00003.jpg", "images/9007-synth_00023.jpg"})
    EXPECT_TRUE(read_text(dir.path() / "a" / image) == read_text(dir.path() / "b" / image))
        << image << ": threads must not change the output";
  EXPECT_NE(read_text(dir.path() / "a/annotations.yaml"),
            read_text(dir.path() / "c/annotations.yaml"));
  EXPECT_THROW(write_synthetic_export(dir.str("a"), options, renderer), std::runtime_error)
      << "never overwrites";

  DatasetOptions convert;
  convert.strict = true;
  Report report;
  PreparedDataset data =
      prepare_dataset({{dir.str("a/annotations.yaml"), dir.str("a/images")}}, convert, report);
  check_images_decode(data, convert, report);
  EXPECT_TRUE(report.ok(true)) << report.summary(true);
  EXPECT_EQ(report.counts().images, 24);
  EXPECT_GT(report.counts().boxes.at("ball"), 12);
  EXPECT_GT(report.counts().boxes.at("goalpost"), 3);
  std::set<std::string> groups;
  for (const auto& image : data.images) groups.insert(image.group);
  EXPECT_EQ(groups.size(), 8u) << "scenes are spread over imagesets, the split groups";
}
