#include <algorithm>
#include <chrono>

#include <gtest/gtest.h>

#include "test_support.h"
#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"

using namespace xyolo::dataset;

namespace {

ImageEntry image_with(std::vector<Annotation> annotations, int width = 620, int height = 480) {
  ImageEntry image;
  image.name = "img.png";
  image.width = width;
  image.height = height;
  image.annotations = std::move(annotations);
  for (size_t i = 0; i < image.annotations.size(); ++i)
    image.annotations[i].where = {"export.yaml", int(i) + 1};
  return image;
}

Annotation annotation(const std::string& type, std::vector<Point> vector) {
  Annotation a;
  a.type = type;
  a.vector = std::move(vector);
  return a;
}

std::vector<std::string> lines_of(const ImageEntry& image, Report& report,
                                  const LabelOptions& options = {}) {
  std::vector<std::string> lines;
  for (const LabelBox& box : convert_annotations(image, false, options, report))
    lines.push_back(format_label_line(box));
  return lines;
}

// The rule's arithmetic at the foot's own width (at least 2 px), as the conversion issue first
// stated it; the defaults are twice that, at least 16 px (labels.h).
const FootRule kFootWidth{1.0, 2.0};

}  // namespace

TEST(GoalpostFoot, WorkedExampleFromTheIssue) {
  Report report;
  const auto lines = lines_of(
      image_with({annotation("goalpost", {{116, 257}, {128, 255}, {97, 0}, {85, 0}})}), report);
  // The defaults: side 2 x |116 - 128| = 24, centred on x 122, standing on y 257.
  EXPECT_EQ(lines, std::vector<std::string>{"1 0.196774 0.510417 0.038710 0.050000"});
  EXPECT_EQ(report.errors(), 0);
  LabelOptions foot_width;
  foot_width.foot = kFootWidth;
  Report again;
  EXPECT_EQ(
      lines_of(image_with({annotation("goalpost", {{116, 257}, {128, 255}, {97, 0}, {85, 0}})}),
               again, foot_width),
      std::vector<std::string>{"1 0.196774 0.522917 0.019355 0.025000"});
  // A narrow foot gets the 16 px minimum, a short post caps the height: foot 4 px, post 10 px high.
  PixelBox box;
  ASSERT_TRUE(goalpost_foot_box({{100, 300}, {104, 300}, {104, 290}, {100, 290}}, 480, {}, box));
  EXPECT_DOUBLE_EQ(box.x1, 94);
  EXPECT_DOUBLE_EQ(box.x2, 110);
  EXPECT_DOUBLE_EQ(box.y1, 290);
  EXPECT_DOUBLE_EQ(box.y2, 300);
}

TEST(GoalpostFoot, EveryPointOrderGivesTheSameBox) {
  // A post leaning right: foot (200,400),(210,398); top (230,100),(240,102). Hand-computed box:
  // side |200-210| = 10, centre x 205, bottom 400 -> x 200..210, y 390..400.
  std::vector<Point> points = {{200, 400}, {210, 398}, {230, 100}, {240, 102}};
  std::sort(points.begin(), points.end(), [](auto& a, auto& b) { return a.x < b.x; });
  int orders = 0;
  do {
    PixelBox box;
    ASSERT_TRUE(goalpost_foot_box(points, 480, kFootWidth, box));
    EXPECT_DOUBLE_EQ(box.x1, 200);
    EXPECT_DOUBLE_EQ(box.x2, 210);
    EXPECT_DOUBLE_EQ(box.y1, 390);
    EXPECT_DOUBLE_EQ(box.y2, 400);
    ++orders;
  } while (std::next_permutation(points.begin(), points.end(),
                                 [](auto& a, auto& b) { return a.x < b.x; }));
  EXPECT_EQ(orders, 24);
}

TEST(GoalpostFoot, TorsoPointOrders) {
  // The lowest two points at indices (0,3) and (1,2), as 20% and 11% of TORSO-21's posts have them.
  PixelBox box;
  ASSERT_TRUE(
      goalpost_foot_box({{300, 451}, {305, 120}, {318, 122}, {316, 449}}, 480, kFootWidth, box));
  EXPECT_DOUBLE_EQ(box.x1, 300);  // side 16, centre 308, bottom 451
  EXPECT_DOUBLE_EQ(box.x2, 316);
  EXPECT_DOUBLE_EQ(box.y1, 435);
  EXPECT_DOUBLE_EQ(box.y2, 451);
  ASSERT_TRUE(goalpost_foot_box({{50, 10}, {40, 300}, {61, 310}, {70, 12}}, 480, kFootWidth, box));
  EXPECT_DOUBLE_EQ(box.x1, 40);  // foot (61,310),(40,300): side 21, centre 50.5, bottom 310
  EXPECT_DOUBLE_EQ(box.x2, 61);
  EXPECT_DOUBLE_EQ(box.y1, 289);
  EXPECT_DOUBLE_EQ(box.y2, 310);
}

TEST(GoalpostFoot, BoxShapedPostMinimumSideHeightCapAndHiddenFoot) {
  PixelBox box;
  // 2-point post (a whole-post box) = its 4 corners: foot is its bottom edge, 8 px wide.
  ASSERT_TRUE(goalpost_foot_box({{357, 388}, {365, 425}}, 600, kFootWidth, box));
  EXPECT_DOUBLE_EQ(box.x1, 357);
  EXPECT_DOUBLE_EQ(box.x2, 365);
  EXPECT_DOUBLE_EQ(box.y1, 417);
  EXPECT_DOUBLE_EQ(box.y2, 425);
  // A vertical foot (both lowest points at one x) still gets a 2 px box.
  ASSERT_TRUE(
      goalpost_foot_box({{100, 300}, {100, 298}, {90, 10}, {95, 10}}, 480, kFootWidth, box));
  EXPECT_DOUBLE_EQ(box.x2 - box.x1, 2);
  // Never taller than the post: a wide, 5 px high post.
  ASSERT_TRUE(
      goalpost_foot_box({{100, 300}, {140, 300}, {140, 295}, {100, 295}}, 480, kFootWidth, box));
  EXPECT_DOUBLE_EQ(box.x2 - box.x1, 40);
  EXPECT_DOUBLE_EQ(box.y2 - box.y1, 5);
  // Lowest point on the bottom edge (y >= height - 1): the foot is out of view.
  EXPECT_FALSE(
      goalpost_foot_box({{100, 479}, {110, 470}, {100, 0}, {110, 0}}, 480, kFootWidth, box));
  EXPECT_TRUE(
      goalpost_foot_box({{100, 478.5}, {110, 470}, {100, 0}, {110, 0}}, 480, kFootWidth, box));
  EXPECT_THROW(goalpost_foot_box({{1, 2}, {3, 4}, {5, 6}}, 480, kFootWidth, box),
               std::invalid_argument);
}

TEST(Labels, BallIsTheEnclosingBox) {
  Report report;
  EXPECT_EQ(lines_of(image_with({annotation("ball", {{292, 245}, {261, 215}})}), report),
            std::vector<std::string>{"0 0.445968 0.479167 0.050000 0.062500"});
}

TEST(Labels, CountsDropsNegativesAndFlags) {
  Report report;
  Annotation blurred = annotation("ball", {{10, 10}, {20, 20}});
  blurred.blurred = true;
  Annotation concealed = annotation("Goal Post", {{30, 100}, {40, 100}, {40, 50}, {30, 50}});
  concealed.concealed = true;
  Annotation absent;
  absent.type = "ball";
  absent.in_image = false;
  const auto lines =
      lines_of(image_with({blurred, concealed, absent, annotation("robot", {{1, 1}, {5, 5}}),
                           annotation("L-Intersection", {{3, 3}}),
                           annotation("goalpost", {{1, 479.5}, {9, 470}, {1, 9}, {9, 9}})}),
               report);
  EXPECT_EQ(lines.size(), 2u);
  const Counts& c = report.counts();
  EXPECT_EQ(c.annotations, 6);
  EXPECT_EQ(c.not_in_image, 1);
  EXPECT_EQ(c.blurred_kept, 1);
  EXPECT_EQ(c.concealed_kept, 1);
  EXPECT_EQ(c.dropped_by_type.at("robot"), 1);
  EXPECT_EQ(c.dropped_by_type.at("L-Intersection"), 1);
  EXPECT_EQ(c.goalpost_foot_not_visible, 1);
  EXPECT_EQ(c.boxes.at("ball"), 1);
  EXPECT_EQ(c.boxes.at("goalpost"), 1);
  EXPECT_EQ(c.negatives, 0);
  EXPECT_EQ(report.warnings() + report.errors(), 0);

  Report dropping;
  LabelOptions options;
  options.drop_blurred = options.drop_concealed = true;
  EXPECT_TRUE(lines_of(image_with({blurred, concealed}), dropping, options).empty());
  EXPECT_EQ(dropping.counts().dropped_blurred, 1);
  EXPECT_EQ(dropping.counts().dropped_concealed, 1);
  EXPECT_EQ(dropping.counts().negatives, 1) << "an image left with no box is a negative";
}

TEST(Labels, ReportsBadAnnotations) {
  Report report;
  lines_of(image_with({annotation("ball", {{10, 10}}),                    // 1: one point
                       annotation("goalpost", {{1, 1}, {2, 2}, {3, 3}}),  // 2: three points
                       annotation("ball", {{600, 10}, {622, 20}}),        // 3: 2 px out
                       annotation("ball", {{600, 10}, {620.5, 20}}),      // 4: clipped
                       annotation("ball", {{50, 10}, {50, 20}}),          // 5: zero area
                       annotation("ball", {{600, 10}, {620.5, 20}}),      // 6: duplicate of 4
                       annotation("referee", {{1, 1}, {2, 2}}),           // 7: unknown
                       annotation("ball", {{-0.5, 0}, {10, 10}})}),       // 8: clipped
           report);
  const auto problems = report.problems();
  ASSERT_EQ(problems.size(), 8u);
  EXPECT_EQ(problems[0].str(),
            "export.yaml:1: error: a ball needs 2 points, got 1 (image img.png, annotation 0)");
  EXPECT_EQ(problems[1].str(),
            "export.yaml:2: error: a goalpost needs 4 points (or 2 for a box), got 3 (image "
            "img.png, annotation 1)");
  EXPECT_EQ(problems[2].str(),
            "export.yaml:3: error: point (622, 20) outside the 620x480 image (image img.png, "
            "annotation 2)");
  EXPECT_EQ(problems[3].severity, Severity::kWarning);
  EXPECT_EQ(problems[4].str(),
            "export.yaml:5: error: zero-area box (50, 10)-(50, 20) (image img.png, annotation 4)");
  EXPECT_EQ(problems[5].str(),
            "export.yaml:6: warning: duplicate of an earlier ball annotation (dropped) (image "
            "img.png, annotation 5)");
  EXPECT_EQ(problems[6].severity, Severity::kWarning);
  EXPECT_NE(problems[6].message.find("unknown annotation type 'referee'"), std::string::npos);
  EXPECT_EQ(problems[7].severity, Severity::kWarning);
  EXPECT_EQ(report.errors(), 4);
  EXPECT_EQ(report.warnings(), 4);
  EXPECT_FALSE(report.ok(false));
  EXPECT_EQ(report.counts().clipped, 2);
  EXPECT_EQ(report.counts().duplicates, 1);
  EXPECT_EQ(report.counts().unknown_types.at("referee"), 1);
}

// Duplicates are found through a hash of the annotations, not by comparing each with every kept
// one: 200,000 on one image (20 billion comparisons the old way, minutes) take well under a second.
// Case of the type and the sign of a zero do not make annotations different.
TEST(Labels, DuplicatesAmongManyAnnotations) {
  std::vector<Annotation> many;
  for (int k = 0; k < 200000; ++k) {
    const double x = k % 600, y = (k / 600) % 440 + (k / 264000.0);
    many.push_back(annotation("ball", {{x, y}, {x + 3 + k % 7, y + 3}}));
  }
  many.push_back(annotation("Ball", {{0, 0}, {3, 3}}));     // = annotation 0 but for the case
  many.push_back(annotation("ball", {{-0.0, 0}, {3, 3}}));  // = annotation 0: -0 is 0
  many.push_back(annotation("goalpost", {{0, 0}, {3, 3}}));
  Report report;
  const auto start = std::chrono::steady_clock::now();
  const auto lines = lines_of(image_with(many, 640, 480), report);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(report.counts().duplicates, 2) << "the 200,000 are distinct";
  EXPECT_EQ(lines.size(), 200001u) << "and the goal post is kept";
  EXPECT_LT(seconds, 10.0) << "quadratic again?";
}

TEST(Labels, ClassAliases) {
  ClassMap map;
  map.add_aliases("Poteau=goalpost, balle=ball");
  EXPECT_EQ(map.class_of("poteau"), 1);
  EXPECT_EQ(map.class_of("BALLE"), 0);
  EXPECT_EQ(map.class_of("left_goalpost"), 1);
  EXPECT_THROW(map.add_aliases("x=referee"), std::invalid_argument);
  EXPECT_THROW(map.add_aliases("nonsense"), std::invalid_argument);
}

// The totals of the 500-image TORSO-21 sample under the default rule, cross-checked when they were
// committed with an independent PyYAML script applying the same rule.
TEST(Labels, TorsoSampleTotals) {
  XYOLO_REQUIRE_SHARED_DATA(path, "torso21/annotations-500.yaml");
  const Export e = read_imagetagger_yaml(path);
  Report report;
  std::vector<std::string> worked;
  for (const ImageEntry& image : e.images) {
    const auto boxes = convert_annotations(image, false, {}, report);
    if (image.name == "1028-img00691.png")
      for (const auto& b : boxes) worked.push_back(format_label_line(b));
  }
  EXPECT_EQ(worked, (std::vector<std::string>{"1 0.196774 0.510417 0.038710 0.050000",
                                              "0 0.445968 0.479167 0.050000 0.062500"}));
  const Counts& c = report.counts();
  EXPECT_EQ(c.images, 500);
  EXPECT_EQ(c.annotations, 3835);
  EXPECT_EQ(c.boxes.at("ball"), 326);
  EXPECT_EQ(c.boxes.at("goalpost"), 401);
  EXPECT_EQ(c.not_in_image, 1660);
  EXPECT_EQ(c.goalpost_foot_not_visible, 6);
  EXPECT_EQ(c.negatives, 108);
  EXPECT_EQ(c.blurred_kept, 38);
  EXPECT_EQ(c.concealed_kept, 54);
  EXPECT_EQ(c.dropped_by_type, (std::map<std::string, int>{{"L-Intersection", 597},
                                                           {"T-Intersection", 493},
                                                           {"X-Intersection", 216},
                                                           {"obstacle", 12},
                                                           {"robot", 124}}));
  EXPECT_EQ(report.errors(), 0);
  EXPECT_EQ(report.warnings(), 0);
}
