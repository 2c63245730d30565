// From ImageTagger annotations to Darknet boxes: ball = the enclosing box of its vector, goal post
// = a box on the bottom of the post (its foot), as the xYOLO paper detects it.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "xyolo/dataset/annotation.h"
#include "xyolo/dataset/report.h"

namespace xyolo::dataset {

// Which annotation types become which classes. Type names are compared case-insensitively.
struct ClassMap {
  std::vector<std::string> names = {"ball", "goalpost"};
  // type -> class index; defaults: ball -> 0; goalpost, goal post, left_goalpost, right_goalpost
  // -> 1.
  std::map<std::string, int> classes = {
      {"ball", 0}, {"goalpost", 1}, {"goal post", 1}, {"left_goalpost", 1}, {"right_goalpost", 1}};
  // Types known and dropped (counted, no warning).
  std::set<std::string> dropped = {
      "robot",          "obstacle",   "human",    "parking", "l-intersection", "t-intersection",
      "x-intersection", "field edge", "crossbar", "top_bar", "penalty mark",   "center point"};
  // The class of the goal post foot rule, -1 for none.
  int goalpost_class() const;
  // Adds "TYPE=CLASS" aliases, e.g. "goal=goalpost,Ball=ball". Throws std::invalid_argument.
  void add_aliases(const std::string& spec);
  // Class index of a type, -1 when it is dropped or unknown.
  int class_of(const std::string& type) const;
  bool is_dropped(const std::string& type) const;
};

// The goal-post foot rule. The foot is the two lowest points (largest y; ImageTagger's point order
// is arbitrary); the box is side = side_scale * |x_a - x_b| (at least min_side_px) wide, centred on
// their mean x, its bottom edge at the lowest point's y, and its height the side, capped at the
// post's height (max y - min y). A post whose lowest point lies at y >= height - hidden_foot_px
// shows no foot and is dropped. The bottom edge's centre is the foot either way.
// Why twice the foot's width, at least 16 px: with the foot's own width, robocup_ml's feet are
// 3-6 px at 256x256, where a 1 px error in x and y is below IoU 0.5; measured (docs/accuracy.md):
// the demo's post-foot AP went from 6.7% to 66%, robocup_ml's from 2-4% to 7% (5-minute runs).
// Worked example (TORSO-21 1028-img00691.png, 620x480): [[116,257],[128,255],[97,0],[85,0]] ->
// side 2 x 12 = 24, x 110..134, y 233..257 -> "1 0.196774 0.510417 0.038710 0.050000".
struct FootRule {
  double side_scale = 2.0;
  double min_side_px = 16.0;
  bool cap_at_post_height = true;
  double hidden_foot_px = 1.0;
};

// How Darknet-dataset goal posts (whole-post boxes) are taken.
enum class GoalpostBoxes { kAuto, kAsIs, kFoot };

struct LabelOptions {
  ClassMap classes;
  FootRule foot;
  bool drop_blurred = false;
  bool drop_concealed = false;
  // kAuto: the foot rule for ImageTagger exports, boxes as they are for Darknet datasets.
  GoalpostBoxes goalpost_boxes = GoalpostBoxes::kAuto;
  // Points at most this far outside the image are clipped with a warning; further out is an error.
  double clip_tolerance_px = 1.0;
};

// A Darknet box, normalised to the image: centre, width and height in [0, 1].
struct LabelBox {
  int cls = 0;
  double cx = 0, cy = 0, w = 0, h = 0;
  bool operator==(const LabelBox& o) const {
    return cls == o.cls && cx == o.cx && cy == o.cy && w == o.w && h == o.h;
  }
};

// A box in pixels: x1 <= x2, y1 <= y2.
struct PixelBox {
  double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
};

// The foot box of a goal post polygon (2 points are taken as a box's 4 corners). Returns false when
// the foot is not visible (lowest point on the bottom edge). Throws std::invalid_argument for a
// vector of other than 2 or 4 points.
bool goalpost_foot_box(const std::vector<Point>& vector, int image_height, const FootRule& rule,
                       PixelBox& box);

// Converts one image's annotations into boxes, counting into report.counts and reporting problems
// (wrong point counts, points outside the image, zero-area boxes, duplicates, unknown types). The
// image's width and height must be known. `boxes_are_labels`: the export holds Darknet boxes.
std::vector<LabelBox> convert_annotations(const ImageEntry& image, bool boxes_are_labels,
                                          const LabelOptions& options, Report& report);

// "1 0.196774 0.522917 0.019355 0.025000": a Darknet label line, 6 decimals.
std::string format_label_line(const LabelBox& box);

}  // namespace xyolo::dataset
