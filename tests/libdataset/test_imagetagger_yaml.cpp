#include <gtest/gtest.h>

#include <chrono>

#include "test_support.h"
#include "xyolo/dataset/readers.h"

using namespace xyolo::dataset;
using xyolo::testing::TempDir;
using xyolo::testing::write_text;

namespace {

Export parse(const TempDir& dir, const std::string& text, const std::string& name = "export.yaml") {
  write_text(dir.str(name), text);
  return read_imagetagger_yaml(dir.str(name));
}

std::string error_of(const TempDir& dir, const std::string& text) {
  return xyolo::testing::message_of<InputError>([&] { parse(dir, text); });
}

}  // namespace

TEST(ImageTaggerYaml, ReadsTorsoMergedShapeWithAnchors) {
  TempDir dir;
  const Export e = parse(dir, R"(images:
  1028-img00691.png:
    annotations:
    - {blurred: false, concealed: false, in_image: true, type: goalpost,
       vector: [[116,257],[128,255],[97,0],[85,0]]}
    - {blurred: true, concealed: false, in_image: true, type: ball, vector: [[261,215],[292,245]]}
    - {in_image: false, type: ball}
    height: 480
    id: 684014
    metadata: &id001
      Natural light: 'False'
    width: 620
  1029-other.png:
    annotations: []
    height: 240
    metadata: *id001
    width: 320
)");
  ASSERT_EQ(e.images.size(), 2u);
  const ImageEntry& image = e.images[0];
  EXPECT_EQ(image.name, "1028-img00691.png");
  EXPECT_EQ(image.width, 620);
  EXPECT_EQ(image.height, 480);
  EXPECT_EQ(image.imageset, "1028") << "TORSO-21 names are <imagesetId>-<name>";
  ASSERT_EQ(image.annotations.size(), 3u);
  EXPECT_EQ(image.annotations[0].vector,
            (std::vector<Point>{{116, 257}, {128, 255}, {97, 0}, {85, 0}}));
  EXPECT_EQ(image.annotations[0].where.line, 4);
  EXPECT_TRUE(image.annotations[1].blurred);
  EXPECT_FALSE(image.annotations[2].in_image);
  EXPECT_EQ(e.images[1].imageset, "1029");
  EXPECT_TRUE(e.images[1].annotations.empty());
}

TEST(ImageTaggerYaml, ReadsPerImagesetExport) {
  TempDir dir;
  const Export e = parse(dir, R"(metadata: {League: HSL, Natural light: 'False'}
labels:
  10.jpg:
    width: 1440
    height: 1080
    id: 690156
    annotations:
    - blurred: false
      concealed: true
      in_image: true
      type: ball
      vector:
      - [1220, 157]
      - [1250, 190]
)",
                         "imageset-1067.export.yaml");
  ASSERT_EQ(e.images.size(), 1u);
  EXPECT_EQ(e.images[0].imageset, "imageset-1067") << "one per-imageset export is one imageset";
  EXPECT_TRUE(e.images[0].annotations[0].concealed);
  EXPECT_EQ(e.images[0].annotations[0].where.line, 8);
}

TEST(ImageTaggerYaml, ReadsTheOlderKeysAndTrailingCommas) {
  TempDir dir;
  const Export e = parse(dir, R"(set: bitbots-montreal-game02
images:
  montreal-game02_aa_000001.png:
    width: 800
    height: 600
    annoamount: 2
    annotations:
      - {type: goalpost, inimage: true, vector: [[469,20],[457,24],[449,264],[463,261],]}
      - {type: ball, inimage: false, vector: [notinimage]}
      - {type: ball, vector: [notinimage]}
)");
  ASSERT_EQ(e.images.size(), 1u);
  const auto& a = e.images[0].annotations;
  ASSERT_EQ(a.size(), 3u);
  EXPECT_TRUE(a[0].in_image);
  EXPECT_EQ(a[0].vector.size(), 4u) << "a flow list's trailing comma adds no point";
  EXPECT_EQ(a[0].vector[3], (Point{463, 261}));
  EXPECT_FALSE(a[1].in_image);
  EXPECT_FALSE(a[2].in_image);
  EXPECT_EQ(e.images[0].imageset, "bitbots-montreal-game02");
}

TEST(ImageTaggerYaml, SchemaProblemsNameTheYamlLine) {
  TempDir dir;
  const std::string file = dir.str("export.yaml");
  std::string message = error_of(dir, "images:\n  a.png:\n    width: 10\n    height: wide\n");
  EXPECT_EQ(message.rfind(file + ":4: not an ImageTagger YAML export: at images.a.png.height", 0),
            0u)
      << message;
  message = error_of(dir,
                     "images:\n  a.png:\n    width: 10\n    height: 10\n    annotations:\n"
                     "    - {type: ball, vector: [[1,2,3]]}\n");
  EXPECT_EQ(
      message.rfind(
          file + ":6: not an ImageTagger YAML export: at images.a.png.annotations.0.vector", 0),
      0u)
      << message;
  message = error_of(dir, "images:\n  a.png:\n    height: 10\n");
  EXPECT_EQ(message.rfind(file + ":2: not an ImageTagger YAML export: at images.a.png: Missing "
                                 "required property 'width'",
                          0),
            0u)
      << message;
  message = error_of(dir, "pictures: {}\n");
  EXPECT_EQ(message.rfind(file + ":1: not an ImageTagger YAML export", 0), 0u) << message;
  message = error_of(dir, "images:\n  a.png: {width: 1\n");
  EXPECT_EQ(message.rfind(file + ":", 0), 0u) << message;
  EXPECT_NE(message.find("YAML syntax"), std::string::npos) << message;
}

// Found by fuzz_imagetagger_yaml: an image named twice was one entry to the schema and two to
// the reader, which met an annotation without a type. Repeated keys are errors at their line.
TEST(ImageTaggerYaml, RepeatedKeysAreErrors) {
  TempDir dir;
  EXPECT_EQ(error_of(dir,
                     "images:\n  a.png:\n    width: 8\n    height: 8\n    annotations:\n"
                     "    - {foo: 1}\n  a.png:\n    width: 8\n    height: 8\n"),
            dir.str("export.yaml") + ":7: key 'a.png' repeated (first on line 2)");
}

// Issue 19: nested aliases (a "billion laughs" file) are refused before they fill the memory.
TEST(ImageTaggerYaml, ExponentialAliasesAreRefused) {
  TempDir dir;
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string previous = "*a" + std::to_string(i - 1);
    text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) text += (k ? ", " : "") + previous;
    text += "]\n";
  }
  const auto start = std::chrono::steady_clock::now();
  const std::string message = error_of(dir, text);
  EXPECT_NE(message.find("YAML aliases expand to more than 1000000 nodes: refused"),
            std::string::npos)
      << message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30);
}

// Found by fuzz_augment_config: 100,000 nested sequences overflowed the stack.
TEST(ImageTaggerYaml, DeepNestingIsRefused) {
  TempDir dir;
  EXPECT_EQ(error_of(dir, "images: " + std::string(100000, '[')),
            dir.str("export.yaml") + ":1: YAML nested deeper than 200 levels: refused");
}

TEST(ImageTaggerYaml, ReadsTheRealTorsoSamples) {
  XYOLO_REQUIRE_SHARED_DATA(merged, "torso21/annotations-500.yaml");
  XYOLO_REQUIRE_SHARED_DATA(imageset, "torso21/imageset-1067.export.yaml");
  const Export e = read_imagetagger_yaml(merged);
  EXPECT_EQ(e.images.size(), 500u);
  EXPECT_EQ(e.images[0].name, "1028-img00155.png");
  const Export one = read_imagetagger_yaml(imageset);
  EXPECT_GT(one.images.size(), 0u);
  for (const auto& image : one.images) EXPECT_EQ(image.imageset, "imageset-1067");
}
