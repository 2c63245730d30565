// The dataset `xyolo convert` writes from the real robocup_ml export trains in Debian's darknet
// (the original Darknet, run from inside the dataset folder as its users do) and reads back into
// identical boxes.
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "test_support.h"
#include "xyolo/dataset/dataset.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;
using namespace xyolo::dataset;

namespace {

const char* kDarknet = "/usr/bin/darknet";

// A copy of examples/xyolo.cfg that runs a few quick iterations: batch 8, no burn-in.
std::string quick_cfg() {
  std::string cfg = read_text(fs::path(source_dir()) / "examples/xyolo.cfg");
  cfg = std::regex_replace(cfg, std::regex("\nbatch=64"), "\nbatch=8");
  cfg = std::regex_replace(cfg, std::regex("\nmax_batches=6000"), "\nmax_batches=4");
  cfg = std::regex_replace(cfg, std::regex("\nburn_in=1000"), "\nburn_in=0");
  return cfg;
}

std::map<std::string, std::vector<std::string>> label_lines(const PreparedDataset& data) {
  std::map<std::string, std::vector<std::string>> lines;
  for (const PreparedImage& image : data.images) {
    auto& list = lines[fs::path(image.name).stem().string()];
    for (const LabelBox& box : image.boxes) list.push_back(format_label_line(box));
  }
  return lines;
}

}  // namespace

TEST(DarknetCompat, RobocupMlTrainsInDebiansDarknetAndReadsBack) {
  XYOLO_REQUIRE_SHARED_DATA(export_path, "robocup_ml.imagetagger.txt");
  XYOLO_REQUIRE_SHARED_DATA(images, "robocup_ml/images");
  if (!fs::exists(kDarknet))
    GTEST_SKIP() << "Debian's darknet is not installed (scripts/setup.sh installs it)";
  TempDir dir{"xyolo-darknet"};
  // A parent path with both words the original Darknet rewrites when it looks for labels.
  const fs::path out = dir.path() / "raw" / "images" / "ds";
  const CommandResult converted = run_xyolo("convert '" + export_path + "' --images '" + images +
                                            "' -o '" + out.string() + "' --resize 256x256 --quiet");
  ASSERT_EQ(converted.exit_code, 0) << converted.output;

  // Every listed path resolves inside the dataset; label files are our own files, not links.
  const fs::path root = fs::canonical(out);
  for (const char* list : {"train.txt", "test.txt"}) {
    std::istringstream lines(read_text(out / list));
    for (std::string line; std::getline(lines, line);) {
      const fs::path image = fs::canonical(out / line);
      EXPECT_EQ(image.string().rfind(root.string() + "/", 0), 0u) << line << " -> " << image;
      for (const fs::path label :
           {out / alexeyab_label_path(line), out / pjreddie_label_path(line)}) {
        EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(label))) << label;
        EXPECT_EQ(fs::canonical(label).string().rfind(root.string() + "/", 0), 0u) << label;
      }
    }
  }

  write_text(dir.path() / "quick.cfg", quick_cfg());
  const CommandResult trained =
      run_shell("cd '" + out.string() + "' && timeout 600 " + kDarknet +
                " detector train obj.data '" + dir.str("quick.cfg") + "' < /dev/null");
  EXPECT_EQ(trained.output.find("Couldn't open file"), std::string::npos) << trained.output;
  const std::regex iteration(R"(^\s*(\d+): ([-+0-9.naifNAIF]+), ([-+0-9.naifNAIF]+) avg)");
  int finite_iterations = 0;
  std::istringstream lines(trained.output);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, iteration) && std::isfinite(std::stod(m[2].str())))
      ++finite_iterations;
  }
  EXPECT_GE(finite_iterations, 3) << trained.output.substr(
      trained.output.size() > 3000 ? trained.output.size() - 3000 : 0);

  // Read back with our own Darknet reader: the same boxes, line for line.
  DatasetOptions options;
  Report original_report, read_back_report;
  const PreparedDataset original =
      prepare_dataset({{export_path, images}}, options, original_report);
  const PreparedDataset read_back =
      prepare_dataset({{out.string(), ""}}, options, read_back_report);
  EXPECT_TRUE(read_back_report.ok(true)) << read_back_report.summary(true);
  EXPECT_EQ(read_back.images.size(), original.images.size());
  const auto expected = label_lines(original);
  const auto actual = label_lines(read_back);
  EXPECT_EQ(actual.size(), expected.size());
  int differing = 0;
  for (const auto& [name, lines] : expected) {
    auto found = actual.find(name);
    if (found == actual.end() || found->second != lines)
      ADD_FAILURE() << name << " read back differently" << (++differing > 5 ? "" : "");
  }
}
