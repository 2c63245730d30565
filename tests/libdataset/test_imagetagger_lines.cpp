#include <gtest/gtest.h>

#include "test_support.h"
#include "xyolo/dataset/readers.h"

using namespace xyolo::dataset;
using xyolo::testing::TempDir;
using xyolo::testing::write_text;

namespace {

Export parse(const TempDir& dir, const std::string& text) {
  write_text(dir.str("export.txt"), text);
  return read_imagetagger_lines(dir.str("export.txt"));
}

// The error a malformed export raises: its message, which starts with "FILE:LINE: ".
std::string error_of(const TempDir& dir, const std::string& text) {
  return xyolo::testing::message_of<InputError>([&] { parse(dir, text); });
}

}  // namespace

TEST(ImageTaggerLines, ParsesBoxesPolygonsFlagsAndNotInImage) {
  TempDir dir;
  const Export e =
      parse(dir,
            "a.jpg|ball|{\"x1\": 10, \"y1\": 20, \"x2\": 30, \"y2\": 40}|b\n"
            "a.jpg|goalpost|{'x1': 1,'y1': 2,'x2': 3,'y2': 4,'x3': 5,'y3': 6,'x4': 7,'y4': 8,}|bc\n"
            "\n"
            "b.jpg|ball|not in image\n"
            "c.jpg|robot|{}|\r\n");
  ASSERT_EQ(e.images.size(), 3u);
  EXPECT_EQ(e.format, ExportFormat::kImageTaggerLines);
  const auto& a = e.images[0];
  EXPECT_EQ(a.name, "a.jpg");
  ASSERT_EQ(a.annotations.size(), 2u);
  EXPECT_EQ(a.annotations[0].type, "ball");
  EXPECT_TRUE(a.annotations[0].blurred);
  EXPECT_FALSE(a.annotations[0].concealed);
  EXPECT_EQ(a.annotations[0].vector, (std::vector<Point>{{10, 20}, {30, 40}}));
  EXPECT_EQ(a.annotations[0].where.line, 1);
  EXPECT_EQ(a.annotations[1].vector.size(), 4u);
  EXPECT_EQ(a.annotations[1].vector[3], (Point{7, 8}));
  EXPECT_TRUE(a.annotations[1].blurred && a.annotations[1].concealed);
  EXPECT_EQ(a.annotations[1].where.line, 2);
  EXPECT_FALSE(e.images[1].annotations[0].in_image);
  EXPECT_EQ(e.images[1].annotations[0].where.line, 4);
  EXPECT_FALSE(e.images[2].annotations[0].in_image);
  EXPECT_EQ(e.images[0].width, 0) << "the line format records no sizes";
  EXPECT_EQ(e.sha256.size(), 64u);
}

TEST(ImageTaggerLines, MalformedLinesNameFileAndLine) {
  TempDir dir;
  const std::string file = dir.str("export.txt");
  const std::string good = "a.jpg|ball|{\"x1\": 1, \"y1\": 2, \"x2\": 3, \"y2\": 4}|\n";
  EXPECT_EQ(
      error_of(dir, good + "a.jpg|ball\n"),
      file + ":2: expected IMAGE|TYPE|VECTOR|FLAGS or IMAGE|TYPE|not in image, got 2 field(s)");
  EXPECT_NE(error_of(dir, good + good + "a.jpg|ball|{\"x1\": 1, \"y1\": |\n")
                .find(file + ":3: vector is not a JSON object"),
            std::string::npos);
  EXPECT_NE(error_of(dir, "a.jpg|ball|{\"x1\": 1, \"z1\": 2}|\n").find(file + ":1: vector"),
            std::string::npos)
      << error_of(dir, "a.jpg|ball|{\"x1\": 1, \"z1\": 2}|\n");
  EXPECT_NE(error_of(dir, "a.jpg|ball|{\"x1\": \"one\", \"y1\": 2}|\n").find(file + ":1: vector"),
            std::string::npos);
  EXPECT_EQ(error_of(dir, "a.jpg|ball|{\"x1\": 1, \"y1\": 2, \"x2\": 3}|\n"),
            file + ":1: vector has x2 without y2");
  EXPECT_EQ(error_of(dir, "a.jpg|ball|{\"x1\": 1, \"y1\": 2, \"x3\": 3, \"y3\": 3}|\n"),
            file + ":1: vector skips point 2 (has x3)");
  EXPECT_EQ(error_of(dir, "a.jpg|ball|{\"x1\": 1, \"y1\": 2}|bz\n"),
            file + ":1: unknown flag 'z' (expected b = blurred, c = concealed)");
  EXPECT_EQ(error_of(dir, "|ball|not in image\n"), file + ":1: empty image name");
  // Issue 19: a number past double's range (nlohmann's out_of_range, not a parse_error, escaped
  // as another exception) and a point number past int's.
  EXPECT_EQ(error_of(dir, "a.jpg|ball|{\"x1\": 1e999, \"y1\": 2}|\n").rfind(file + ":1: vector", 0),
            0u);
  EXPECT_EQ(error_of(dir, "a.jpg|ball|{\"x99999999999\": 1, \"y99999999999\": 2}|\n"),
            file + ":1: vector key x99999999999: not a point number");
}

TEST(ImageTaggerLines, DetectsFormat) {
  TempDir dir;
  write_text(dir.str("e.txt"), "\n a.jpg|ball|not in image\n");
  EXPECT_EQ(detect_format(dir.str("e.txt")), ExportFormat::kImageTaggerLines);
  write_text(dir.str("e.yaml"), "images:\n  a.png: {width: 1, height: 1}\n");
  EXPECT_EQ(detect_format(dir.str("e.yaml")), ExportFormat::kImageTaggerYaml);
  write_text(dir.str("obj.data"), "classes = 2\ntrain = train.txt\n");
  EXPECT_EQ(detect_format(dir.str("obj.data")), ExportFormat::kDarknet);
  EXPECT_EQ(detect_format(dir.str()), ExportFormat::kDarknet);
  write_text(dir.str("odd.txt"), "just words\n");
  EXPECT_THROW(detect_format(dir.str("odd.txt")), InputError);
}

TEST(ImageTaggerLines, ReadsTheRealRobocupMlExport) {
  XYOLO_REQUIRE_SHARED_DATA(path, "robocup_ml.imagetagger.txt");
  const Export e = read_imagetagger_lines(path);
  size_t annotations = 0;
  for (const auto& image : e.images) annotations += image.annotations.size();
  EXPECT_EQ(e.images.size(), 573u);
  EXPECT_EQ(annotations, 5106u);
}

TEST(DarknetLabelPaths, FollowBothDarknets) {
  EXPECT_EQ(pjreddie_label_path("images/a.jpg"), "labels/a.txt");
  EXPECT_EQ(pjreddie_label_path("raw/images/a.png"), "labels/labels/a.txt")
      << "each word is replaced once, in Darknet's order (images first, then raw)";
  EXPECT_EQ(pjreddie_label_path("images/draw.jpg"), "labels/dlabels.txt");
  EXPECT_EQ(alexeyab_label_path("images/a.jpg"), "images/a.txt");
}
