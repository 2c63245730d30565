// End-to-end tests of `xyolo convert` and `xyolo validate`: malformed inputs fail with one clear
// error naming the file and line and leave no output folder behind.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

namespace {

// A folder with two small JPEGs (64x48) and an export written per test.
class ConvertFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir.path() / "images");
    const cv::Mat pixels(48, 64, CV_8UC3, cv::Scalar(40, 160, 40));
    cv::imwrite(dir.str("images/a.jpg"), pixels);
    cv::imwrite(dir.str("images/b.jpg"), pixels);
  }

  // Runs convert on `export_text` (file name chosen by extension) and returns the result.
  CommandResult convert(const std::string& export_text, const std::string& file = "export.txt",
                        const std::string& extra = "") {
    write_text(dir.path() / file, export_text);
    return run_xyolo("convert '" + dir.str(file) + "' --images '" + dir.str("images") + "' -o '" +
                     out() + "' --quiet " + extra);
  }

  std::string out() const { return dir.str("out/ds"); }

  // Nothing of the dataset may exist after a failure: neither the folder nor a temporary sibling.
  void expect_nothing_written() {
    EXPECT_FALSE(fs::exists(out()));
    if (fs::exists(dir.path() / "out"))
      for (const auto& entry : fs::directory_iterator(dir.path() / "out"))
        ADD_FAILURE() << "left behind: " << entry.path();
  }

  void expect_failure(const CommandResult& r, const std::string& where, const std::string& words) {
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(where), std::string::npos) << "expected '" << where << "' in:\n"
                                                       << r.output;
    EXPECT_NE(r.output.find(words), std::string::npos) << "expected '" << words << "' in:\n"
                                                       << r.output;
    expect_nothing_written();
  }

  TempDir dir{"xyolo-convert"};
  const std::string ball = "a.jpg|ball|{\"x1\": 10, \"y1\": 10, \"x2\": 20, \"y2\": 20}|\n";
};

}  // namespace

TEST_F(ConvertFixture, WritesBothDarknetLayouts) {
  const CommandResult r = convert(ball + "b.jpg|ball|not in image\n");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* file :
       {"obj.data", "obj.names", "train.txt", "test.txt", "dataset.json", "validation.json",
        "images/a.jpg", "images/a.txt", "labels/a.txt", "labels/b.txt", "images/b.txt"})
    EXPECT_TRUE(fs::exists(fs::path(out()) / file)) << file;
  EXPECT_EQ(read_text(fs::path(out()) / "labels/a.txt"), "0 0.234375 0.312500 0.156250 0.208333\n");
  EXPECT_EQ(read_text(fs::path(out()) / "images/b.txt"), "")
      << "a negative has an empty label file";
  EXPECT_EQ(read_text(fs::path(out()) / "obj.names"), "ball\ngoalpost\n");
}

// --overwrite replaces a dataset xyolo wrote, and refuses any other folder, leaving it whole.
TEST_F(ConvertFixture, OverwriteReplacesOnlyOurDatasets) {
  ASSERT_EQ(convert(ball).exit_code, 0);
  const CommandResult again =
      convert(ball + "b.jpg|ball|not in image\n", "export.txt", "--overwrite");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(fs::exists(fs::path(out()) / "labels/b.txt")) << "the new dataset replaced the old";
  const fs::path mine = dir.path() / "my-photos";
  write_text(mine / "holiday.jpg", "not ours");
  write_text(dir.path() / "export.txt", ball);
  const CommandResult refused =
      run_xyolo("convert '" + dir.str("export.txt") + "' --images '" + dir.str("images") +
                "' -o '" + mine.string() + "' --quiet --overwrite");
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("is not a dataset xyolo wrote"), std::string::npos)
      << refused.output;
  EXPECT_EQ(read_text(mine / "holiday.jpg"), "not ours");
}

// --resize takes WxH (or WXH) and nothing after it; a bad form is one line, and nothing written.
TEST_F(ConvertFixture, ResizeTakesWidthByHeight) {
  const CommandResult r = convert(ball, "export.txt", "--resize 32X24");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(cv::imread(out() + "/images/a.jpg").size(), cv::Size(32, 24));
  fs::remove_all(out());
  for (const char* bad : {"32x24junk", "32x", "0x24"})
    expect_failure(convert(ball, "export.txt", std::string("--resize ") + bad),
                   std::string("--resize ") + bad, "expected WIDTHxHEIGHT, e.g. 256x256");
}

TEST_F(ConvertFixture, MalformedLine) {
  expect_failure(convert(ball + "a.jpg|ball\n"), dir.str("export.txt") + ":2:", "field(s)");
}

TEST_F(ConvertFixture, MalformedYaml) {
  expect_failure(convert("images:\n  a.jpg: {width: 64, height: 48\n", "export.yaml"),
                 dir.str("export.yaml") + ":", "YAML syntax");
}

TEST_F(ConvertFixture, WrongNumberOfPoints) {
  expect_failure(
      convert(
          ball +
          "b.jpg|goalpost|{\"x1\": 1, \"y1\": 2, \"x2\": 3, \"y2\": 4, \"x3\": 5, \"y3\": 6}|\n"),
      dir.str("export.txt") + ":2: error:", "needs 4 points");
}

TEST_F(ConvertFixture, PointOutsideTheImage) {
  expect_failure(convert("a.jpg|ball|{\"x1\": 10, \"y1\": 10, \"x2\": 66, \"y2\": 20}|\n"),
                 dir.str("export.txt") + ":1: error:", "outside the 64x48 image");
}

TEST_F(ConvertFixture, ClippedPointIsAWarningUnlessStrict) {
  const std::string text = "a.jpg|ball|{\"x1\": 10, \"y1\": 10, \"x2\": 64.5, \"y2\": 20}|\n";
  EXPECT_EQ(convert(text).exit_code, 0);
  fs::remove_all(out());
  expect_failure(convert(text, "export.txt", "--strict"),
                 dir.str("export.txt") + ":1: warning:", "clipped");
}

TEST_F(ConvertFixture, ZeroAreaBox) {
  expect_failure(convert("a.jpg|ball|{\"x1\": 10, \"y1\": 10, \"x2\": 10, \"y2\": 20}|\n"),
                 dir.str("export.txt") + ":1: error:", "zero-area box");
}

TEST_F(ConvertFixture, DuplicateAnnotationFailsStrict) {
  expect_failure(convert(ball + ball, "export.txt", "--strict"),
                 dir.str("export.txt") + ":2: warning:", "duplicate");
}

TEST_F(ConvertFixture, UnknownTypeFailsStrict) {
  expect_failure(convert(ball + "a.jpg|referee|{\"x1\": 1, \"y1\": 1, \"x2\": 5, \"y2\": 5}|\n",
                         "export.txt", "--strict"),
                 dir.str("export.txt") + ":2: warning:", "unknown annotation type 'referee'");
}

TEST_F(ConvertFixture, ImageMissingOnDisk) {
  expect_failure(convert(ball + "c.jpg|ball|not in image\n"),
                 dir.str("export.txt") + ":2: error:", "image missing on disk");
}

TEST_F(ConvertFixture, TruncatedImage) {
  const std::string bytes = read_text(dir.path() / "images/a.jpg");
  write_text(dir.path() / "images/a.jpg", bytes.substr(0, bytes.size() / 2));
  expect_failure(convert(ball), dir.str("export.txt") + ":1: error:", "truncated image");
}

// A header that claims 400 megapixels (a decompression bomb, or a broken writer) is refused from
// the header alone, before anything decodes it.
TEST_F(ConvertFixture, ImageClaimingTooManyPixelsIsRefusedBeforeDecoding) {
  cv::imwrite(dir.str("images/a.png"), cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::string png = read_text(dir.path() / "images/a.png");
  for (int k : {16, 20}) png.replace(size_t(k), 4, std::string("\x00\x00\x4e\x20", 4));  // 20000
  write_text(dir.path() / "images/a.png", png);
  const std::string line = "a.png|ball|{\"x1\": 10, \"y1\": 10, \"x2\": 20, \"y2\": 20}|\n";
  expect_failure(convert(line), dir.str("export.txt") + ":1: error:",
                 "claims 20000x20000 pixels in its header (400 MP, over the limit of 100 MP): not "
                 "decoded; --max-megapixels raises the limit");
}

TEST_F(ConvertFixture, UnreadableImage) {
  write_text(dir.path() / "images/a.jpg", "this is not a picture");
  expect_failure(convert(ball), dir.str("export.txt") + ":1: error:", "not a JPEG or PNG");
}

TEST_F(ConvertFixture, CorruptImageDataFailsAtDecode) {
  // A JPEG whose header and end marker are intact but whose data is garbage: only decoding sees it.
  std::string bytes = read_text(dir.path() / "images/a.jpg");
  const size_t scan = bytes.find("\xFF\xDA");
  ASSERT_NE(scan, std::string::npos);
  for (size_t i = 2; i < 6; ++i) bytes[scan + i] = '\xFF';
  write_text(dir.path() / "images/a.jpg", bytes);
  const CommandResult r =
      run_xyolo("validate '" + (write_text(dir.path() / "e.txt", ball), dir.str("e.txt")) +
                "' --images '" + dir.str("images") + "' --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir.str("e.txt") + ":1: error: image " + dir.str("images/a.jpg") +
                          " cannot be decoded"),
            std::string::npos)
      << r.output;
}

TEST_F(ConvertFixture, ImageSizeDiffersFromTheExport) {
  expect_failure(
      convert("images:\n  a.jpg:\n    width: 100\n    height: 100\n    annotations: []\n",
              "export.yaml"),
      dir.str("export.yaml") + ":2: error:", "is 64x48 but the export says 100x100");
}

TEST_F(ConvertFixture, ImageNamesThatEscapeTheFolderAreRejected) {
  expect_failure(convert(ball + "../images/a.jpg|ball|not in image\n"),
                 dir.str("export.txt") + ":2: error:", "'..' in the image name");
  expect_failure(convert(ball + "/etc/hostname|ball|not in image\n"),
                 dir.str("export.txt") + ":2: error:", "absolute image path");
}

TEST_F(ConvertFixture, DuplicateImageNamesAcrossExports) {
  write_text(dir.path() / "one.txt", ball);
  write_text(dir.path() / "two.txt", ball);
  const CommandResult r =
      run_xyolo("convert '" + dir.str("one.txt") + "' '" + dir.str("two.txt") + "' --images '" +
                dir.str("images") + "' -o '" + out() + "' --quiet");
  expect_failure(r, dir.str("two.txt") + ":1: error:",
                 "duplicate image name (first at " + dir.str("one.txt") + ":1)");
}

TEST_F(ConvertFixture, ExistingOutputIsNotTouched) {
  fs::create_directories(out());
  write_text(fs::path(out()) / "keep.txt", "mine");
  const CommandResult r = convert(ball);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("exists"), std::string::npos) << r.output;
  EXPECT_EQ(read_text(fs::path(out()) / "keep.txt"), "mine");
}

TEST(XyoloCommand, HelpListsEverySubcommandAndBadFlagsExit2) {
  const CommandResult help = run_xyolo("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* command : {"synth", "validate", "convert", "show", "stats"})
    EXPECT_NE(help.output.find(command), std::string::npos) << command;
  EXPECT_EQ(run_xyolo("convert --no-such-flag").exit_code, 2);
  EXPECT_EQ(run_xyolo("").exit_code, 2);
}

TEST_F(ConvertFixture, MergesExportsEachWithItsOwnImagesAndWritesAbsolutePaths) {
  fs::create_directories(dir.path() / "second");
  fs::copy_file(dir.path() / "images/a.jpg", dir.path() / "second/c.jpg");
  write_text(dir.path() / "one.txt", ball);
  write_text(dir.path() / "two.yaml",
             "images:\n  c.jpg:\n    width: 64\n    height: 48\n    annotations:\n"
             "    - {type: goalpost, in_image: true, vector: [[10,5],[20,30],[12,5],[18,30]]}\n");
  const CommandResult r =
      run_xyolo("convert '" + dir.str("one.txt") + "' '" + dir.str("two.yaml") + "' --images '" +
                dir.str("images") + "' --images '" + dir.str("second") + "' -o '" + out() +
                "' --absolute-paths --test-fraction 0 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string train = read_text(fs::path(out()) / "train.txt");
  EXPECT_EQ(train, out() + "/images/a.jpg\n" + out() + "/images/c.jpg\n");
  EXPECT_NE(read_text(fs::path(out()) / "obj.data").find("train = " + out() + "/train.txt"),
            std::string::npos);
  // Foot (20,30),(18,30): side 2 x 2 = 4, at least 16; centre 19, bottom 30 -> x 11..27, y 14..30.
  EXPECT_EQ(read_text(fs::path(out()) / "labels/c.txt"), "1 0.296875 0.458333 0.250000 0.333333\n");
  const CommandResult mismatch =
      run_xyolo("convert '" + dir.str("one.txt") + "' '" + dir.str("two.yaml") +
                "' --images a --images b --images c -o '" + out() + "x'");
  EXPECT_EQ(mismatch.exit_code, 1);
  EXPECT_NE(mismatch.output.find("one per export"), std::string::npos) << mismatch.output;
}
