#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "xyolo/dataset/dataset.h"

namespace fs = std::filesystem;
using namespace xyolo::dataset;
using namespace xyolo::testing;

namespace {

// A Darknet dataset with 3 classes in `dir`: one 100x50 image with its label beside it, one with
// its label only under labels/ (the original Darknet's place).
void make_dataset(const TempDir& dir) {
  const cv::Mat pixels(50, 100, CV_8UC3, cv::Scalar(0, 128, 0));
  fs::create_directories(dir.path() / "images");
  cv::imwrite(dir.str("images/one.jpg"), pixels);
  cv::imwrite(dir.str("images/two.png"), pixels);
  write_text(dir.path() / "images/one.txt", "0 0.5 0.5 0.2 0.4\n2 0.1 0.6 0.04 0.5\n");
  write_text(dir.path() / "labels/two.txt", "1 0.5 0.5 0.1 0.1\n");
  write_text(dir.path() / "obj.names", "ball\nrobot\ngoal post\n");
  write_text(dir.path() / "train.txt", "images/one.jpg\n");
  write_text(dir.path() / "test.txt", "images/two.png\n");
  write_text(dir.path() / "obj.data",
             "classes = 3\ntrain = train.txt\nvalid = test.txt\nnames = obj.names\n");
}

std::string error_of(const std::string& path) {
  return message_of<InputError>([&] { read_darknet(path); });
}

}  // namespace

TEST(DarknetReader, ReadsListsLabelsInBothPlacesAndClassNames) {
  TempDir dir;
  make_dataset(dir);
  const Export e = read_darknet(dir.str());
  ASSERT_EQ(e.images.size(), 2u);
  EXPECT_TRUE(e.boxes_are_labels);
  EXPECT_EQ(e.images[0].width, 100);
  EXPECT_EQ(e.images[0].height, 50);
  ASSERT_EQ(e.images[0].annotations.size(), 2u);
  EXPECT_EQ(e.images[0].annotations[0].type, "ball");
  EXPECT_EQ(e.images[0].annotations[0].vector, (std::vector<Point>{{40, 15}, {60, 35}}));
  EXPECT_EQ(e.images[0].annotations[1].type, "goal post");
  EXPECT_EQ(e.images[0].annotations[1].where.line, 2);
  EXPECT_EQ(e.images[1].annotations[0].type, "robot") << "found under labels/";
}

TEST(DarknetReader, BoxesAsTheyAreOrAsFeet) {
  TempDir dir;
  make_dataset(dir);
  Report report;
  DatasetOptions options;
  PreparedDataset data = prepare_dataset({{dir.str(), ""}}, options, report);
  ASSERT_TRUE(report.ok(true)) << report.summary(true);
  ASSERT_EQ(data.images[0].boxes.size(), 2u);
  EXPECT_EQ(format_label_line(data.images[0].boxes[0]), "0 0.500000 0.500000 0.200000 0.400000");
  EXPECT_EQ(format_label_line(data.images[0].boxes[1]), "1 0.100000 0.600000 0.040000 0.500000")
      << "as it is";
  EXPECT_EQ(report.counts().dropped_by_type.at("robot"), 1);

  // The whole post x 8..12, y 17.5..42.5 becomes its foot: a 16 px square (the minimum side; 4 px
  // wide foot) standing on y = 42.5, centred on x 10.
  options.labels.goalpost_boxes = GoalpostBoxes::kFoot;
  Report feet;
  data = prepare_dataset({{dir.str(), ""}}, options, feet);
  EXPECT_EQ(format_label_line(data.images[0].boxes[1]), "1 0.100000 0.690000 0.160000 0.320000");

  // --classes renames ids: robot (1) becomes a ball.
  options.read.darknet_types = {{1, "ball"}};
  Report renamed;
  data = prepare_dataset({{dir.str(), ""}}, options, renamed);
  EXPECT_EQ(data.images[1].boxes.size(), 1u);
  EXPECT_EQ(data.images[1].boxes[0].cls, 0);
}

TEST(DarknetReader, MalformedDatasetsNameFileAndLine) {
  TempDir dir;
  make_dataset(dir);
  write_text(dir.path() / "images/one.txt", "0 0.5 0.5 0.2 0.4\n0 0.5 zero 0.2 0.4\n");
  EXPECT_EQ(error_of(dir.str()),
            dir.str("images/one.txt") + ":2: expected 'CLASS CX CY W H', got '0 0.5 zero 0.2 0.4'");
  write_text(dir.path() / "images/one.txt", "7 0.5 0.5 0.2 0.4\n");
  EXPECT_EQ(error_of(dir.str()),
            dir.str("images/one.txt") + ":1: class 7 outside 0..2 of obj.names");
  make_dataset(dir);
  fs::remove(dir.path() / "labels/two.txt");
  EXPECT_NE(error_of(dir.str()).find("no label file: looked for"), std::string::npos);
  make_dataset(dir);
  write_text(dir.path() / "obj.data", "classes = 3\nnames = obj.names\nvalid = test.txt\n");
  EXPECT_NE(error_of(dir.str()).find(dir.str("obj.data") + ": "), std::string::npos)
      << error_of(dir.str());
  EXPECT_NE(error_of(dir.str()).find("train"), std::string::npos)
      << "the schema names the missing key";
  write_text(dir.path() / "obj.data", "classes = two\ntrain = train.txt\nnames = obj.names\n");
  EXPECT_EQ(error_of(dir.str()).rfind(dir.str("obj.data") + ":1: classes: ", 0), 0u)
      << error_of(dir.str());
  write_text(dir.path() / "obj.data", "classes = 2\ntrain = train.txt\nnames = obj.names\n");
  EXPECT_EQ(error_of(dir.str()),
            dir.str("obj.data") + ":1: classes = 2 but " + dir.str("obj.names") + " has 3 names");
  write_text(dir.path() / "obj.data", "classes 3\n");
  EXPECT_EQ(error_of(dir.str()), dir.str("obj.data") + ":1: expected KEY = VALUE, got 'classes 3'");
}

// Issue 19: a list, obj.data or label rule cannot make us read outside the dataset's folder;
// absolute paths inside it (our --absolute-paths datasets) and symlinks inside it are followed.
TEST(DarknetReader, NamesOutsideTheDatasetFolderAreRefused) {
  TempDir outside;
  make_dataset(outside);  // a dataset's files, but outside the one being read
  TempDir dir;
  make_dataset(dir);
  write_text(dir.path() / "train.txt", "images/one.jpg\n" + outside.str("images/one.jpg") + "\n");
  EXPECT_EQ(error_of(dir.str()), dir.str("train.txt") + ":2: image " +
                                     outside.str("images/one.jpg") +
                                     " lies outside the dataset's folder " + dir.path().string() +
                                     ": a Darknet dataset may name only files inside its folder");
  write_text(dir.path() / "train.txt",
             "images/../../" + outside.path().filename().string() + "/images/one.jpg\n");
  EXPECT_NE(error_of(dir.str()).find(":1: image "), std::string::npos) << error_of(dir.str());
  write_text(dir.path() / "obj.data",
             "classes = 3\ntrain = train.txt\nnames = " + outside.str("obj.names") + "\n");
  EXPECT_EQ(error_of(dir.str()).rfind(
                dir.str("obj.data") + ":3: names " + outside.str("obj.names") + " lies outside", 0),
            0u)
      << error_of(dir.str());
  // Found by fuzz_darknet_dataset: a list line naming a folder tried to read 2^63 bytes.
  make_dataset(dir);
  write_text(dir.path() / "train.txt", "images\n");
  EXPECT_EQ(error_of(dir.str()),
            dir.str("train.txt") + ":1: image " + dir.path().string() + "/images is not a file");
  // Found by fuzz_darknet_dataset: bytes that are not UTF-8 made the schema validator (valijson)
  // read past a table. They are refused before it.
  make_dataset(dir);
  write_text(dir.path() / "obj.data", "classes = 3\ntrain = train.txt\nnames = obj\xff.names\n");
  EXPECT_EQ(error_of(dir.str()), dir.str("obj.data") + ":3: names: text that is not UTF-8");
  // Inside: absolute paths and a symlinked image folder read as before, named from the folder.
  make_dataset(dir);
  write_text(dir.path() / "train.txt", dir.str("images/one.jpg") + "\n");
  fs::create_directory_symlink(outside.path() / "images", dir.path() / "linked");
  write_text(dir.path() / "test.txt", "linked/two.png\n");
  write_text(dir.path() / "linked/two.txt", "1 0.5 0.5 0.1 0.1\n");  // beside it, through the link
  const Export e = read_darknet(dir.str());
  ASSERT_EQ(e.images.size(), 2u);
  EXPECT_EQ(e.images[0].name, "images/one.jpg");
  EXPECT_EQ(e.images[0].images_dir, dir.path().string());
  EXPECT_EQ(e.images[1].name, "linked/two.png");
  EXPECT_EQ(e.images[1].annotations.size(), 1u);
}

// The real robocup_ml Darknet labels (whole-post boxes) as feet agree with the ImageTagger export
// made from them (4-point posts), within the export's integer rounding.
TEST(DarknetReader, RobocupMlFeetMatchTheImageTaggerExport) {
  XYOLO_REQUIRE_SHARED_DATA(folder, "robocup_ml");
  XYOLO_REQUIRE_SHARED_DATA(lines, "robocup_ml.imagetagger.txt");
  DatasetOptions options;
  Report from_lines_report, from_darknet_report;
  const PreparedDataset from_lines =
      prepare_dataset({{lines, folder + "/images"}}, options, from_lines_report);
  options.labels.goalpost_boxes = GoalpostBoxes::kFoot;
  const PreparedDataset from_darknet =
      prepare_dataset({{folder, ""}}, options, from_darknet_report);
  ASSERT_EQ(from_darknet.images.size(), 573u);
  std::map<std::string, const PreparedImage*> by_name;
  for (const auto& image : from_lines.images)
    by_name[fs::path(image.name).filename().string()] = &image;
  int compared = 0;
  for (const auto& image : from_darknet.images) {
    const PreparedImage* other = by_name.at(fs::path(image.name).filename().string());
    ASSERT_EQ(image.boxes.size(), other->boxes.size()) << image.name;
    for (size_t k = 0; k < image.boxes.size(); ++k) {
      const LabelBox &a = image.boxes[k], &b = other->boxes[k];
      EXPECT_EQ(a.cls, b.cls);
      const double px = 1.5 / image.width, py = 1.5 / image.height;
      EXPECT_NEAR(a.cx, b.cx, px) << image.name;
      EXPECT_NEAR(a.cy, b.cy, py) << image.name;
      EXPECT_NEAR(a.w, b.w, 2 * px) << image.name;
      EXPECT_NEAR(a.h, b.h, 2 * py) << image.name;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 1276);
  EXPECT_EQ(from_darknet_report.counts().boxes.at("goalpost"),
            from_lines_report.counts().boxes.at("goalpost"));
}
