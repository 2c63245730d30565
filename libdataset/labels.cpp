#include "xyolo/dataset/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unordered_set>

#include "text_util.h"

namespace xyolo::dataset {

int ClassMap::goalpost_class() const {
  return class_of("goalpost");
}

int ClassMap::class_of(const std::string& type) const {
  auto it = classes.find(to_lower(type));
  return it == classes.end() ? -1 : it->second;
}

bool ClassMap::is_dropped(const std::string& type) const {
  return dropped.count(to_lower(type)) > 0;
}

void ClassMap::add_aliases(const std::string& spec) {
  for (const std::string& item : split(spec, ',')) {
    if (trim(item).empty()) continue;
    const size_t equals = item.find('=');
    if (equals == std::string::npos)
      throw std::invalid_argument("class alias '" + item + "' is not TYPE=CLASS");
    const std::string type = to_lower(trim(item.substr(0, equals)));
    const std::string name = trim(item.substr(equals + 1));
    auto found = std::find(names.begin(), names.end(), name);
    if (found == names.end())
      throw std::invalid_argument("class alias '" + item + "': no class '" + name +
                                  "' (classes: ball, goalpost)");
    classes[type] = int(found - names.begin());
    dropped.erase(type);
  }
}

bool goalpost_foot_box(const std::vector<Point>& vector, int image_height, const FootRule& rule,
                       PixelBox& box) {
  std::vector<Point> points = vector;
  if (points.size() == 2) {  // a box-shaped post: its 4 corners
    const Point a = points[0], b = points[1];
    points = {a, {b.x, a.y}, b, {a.x, b.y}};
  }
  if (points.size() != 4)
    throw std::invalid_argument("a goal post needs 4 points (or 2 for a box), got " +
                                std::to_string(vector.size()));
  // Lowest first; stable so equal heights keep the export's order.
  std::stable_sort(points.begin(), points.end(),
                   [](const Point& a, const Point& b) { return a.y > b.y; });
  const Point& lowest = points[0];
  const Point& second = points[1];
  if (lowest.y >= image_height - rule.hidden_foot_px) return false;
  const double post_height = lowest.y - points[3].y;
  const double side = std::max(rule.side_scale * std::abs(lowest.x - second.x), rule.min_side_px);
  const double height = rule.cap_at_post_height ? std::min(side, post_height) : side;
  const double centre_x = (lowest.x + second.x) / 2;
  box = {centre_x - side / 2, lowest.y - height, centre_x + side / 2, lowest.y};
  return true;
}

std::string format_label_line(const LabelBox& b) {
  char line[96];
  std::snprintf(line, sizeof line, "%d %.6f %.6f %.6f %.6f", b.cls, b.cx, b.cy, b.w, b.h);
  return line;
}

namespace {

PixelBox enclosing_box(const std::vector<Point>& points) {
  PixelBox box{points[0].x, points[0].y, points[0].x, points[0].y};
  for (const Point& p : points) {
    box.x1 = std::min(box.x1, p.x), box.y1 = std::min(box.y1, p.y);
    box.x2 = std::max(box.x2, p.x), box.y2 = std::max(box.y2, p.y);
  }
  return box;
}

std::string point_text(const Point& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%g, %g)", p.x, p.y);
  return text;
}

// Two annotations are the same when their types (in any case) and points are: the key holds the
// lower-case type and the points' bits (+ 0.0 makes -0 and 0 one key). A hash set of keys replaced
// comparing each annotation with every kept one: a million annotations over 10 images took over 5
// minutes that way.
std::string annotation_key(const Annotation& a) {
  std::string key = to_lower(a.type);
  key.push_back('\0');
  for (const Point& p : a.vector) {
    const double xy[2] = {p.x + 0.0, p.y + 0.0};
    key.append(reinterpret_cast<const char*>(xy), sizeof xy);
  }
  return key;
}

}  // namespace

std::vector<LabelBox> convert_annotations(const ImageEntry& image, bool boxes_are_labels,
                                          const LabelOptions& options, Report& report) {
  Counts c;
  c.images = 1;
  std::vector<LabelBox> boxes;
  std::unordered_set<std::string> kept;  // annotation_key of every annotation kept so far
  const double W = image.width, H = image.height;
  const bool foot_rule = options.goalpost_boxes == GoalpostBoxes::kFoot ||
                         (options.goalpost_boxes == GoalpostBoxes::kAuto && !boxes_are_labels);
  for (size_t i = 0; i < image.annotations.size(); ++i) {
    const Annotation& a = image.annotations[i];
    auto error = [&](const std::string& m) { report.error(a.where, image.name, int(i), m); };
    ++c.annotations;
    if (!a.in_image) {
      ++c.not_in_image;
      continue;
    }
    const int cls = options.classes.class_of(a.type);
    if (cls < 0) {
      if (options.classes.is_dropped(a.type)) {
        ++c.dropped_by_type[a.type];
      } else {
        ++c.unknown_types[a.type];
        report.warning(a.where, image.name, int(i),
                       "unknown annotation type '" + a.type +
                           "' (dropped; map it with --class-map TYPE=CLASS)");
      }
      continue;
    }
    if (a.blurred && options.drop_blurred) {
      ++c.dropped_blurred;
      continue;
    }
    if (a.concealed && options.drop_concealed) {
      ++c.dropped_concealed;
      continue;
    }
    const bool goalpost = cls == options.classes.goalpost_class();
    const size_t n = a.vector.size();
    if (goalpost && foot_rule ? (n != 2 && n != 4) : n < 2) {
      error("a " + a.type + " needs " +
            (goalpost && foot_rule ? "4 points (or 2 for a box)" : "2 points") + ", got " +
            std::to_string(n));
      continue;
    }
    if (!kept.insert(annotation_key(a)).second) {
      ++c.duplicates;
      report.warning(a.where, image.name, int(i),
                     "duplicate of an earlier " + a.type + " annotation (dropped)");
      continue;
    }
    std::vector<Point> points = a.vector;
    bool outside = false, clipped = false;
    for (Point& p : points) {
      const double tol = options.clip_tolerance_px;
      if (p.x < -tol || p.x > W + tol || p.y < -tol || p.y > H + tol) {
        error("point " + point_text(p) + " outside the " + std::to_string(image.width) + "x" +
              std::to_string(image.height) + " image");
        outside = true;
        break;
      }
      // Darknet labels carry 6 decimals, so their corners may overshoot an edge by a rounding
      // error; that is taken as it is, not clipped.
      const double kRounding = 1e-3;
      const bool beyond =
          p.x < -kRounding || p.x > W + kRounding || p.y < -kRounding || p.y > H + kRounding;
      if (beyond) clipped = true, p = {std::clamp(p.x, 0.0, W), std::clamp(p.y, 0.0, H)};
    }
    if (outside) continue;
    if (clipped) {
      ++c.clipped;
      report.warning(a.where, image.name, int(i), "points up to 1 px outside the image, clipped");
    }
    PixelBox box = enclosing_box(points);
    if (goalpost && foot_rule) {
      if (!goalpost_foot_box(points, image.height, options.foot, box)) {
        ++c.goalpost_foot_not_visible;
        continue;
      }
      box = {std::max(box.x1, 0.0), std::max(box.y1, 0.0), std::min(box.x2, W),
             std::min(box.y2, H)};
    }
    if (box.x2 - box.x1 <= 0 || box.y2 - box.y1 <= 0) {
      error("zero-area box " + point_text({box.x1, box.y1}) + "-" + point_text({box.x2, box.y2}));
      continue;
    }
    if (a.blurred) ++c.blurred_kept;
    if (a.concealed) ++c.concealed_kept;
    boxes.push_back({cls, (box.x1 + box.x2) / 2 / W, (box.y1 + box.y2) / 2 / H,
                     (box.x2 - box.x1) / W, (box.y2 - box.y1) / H});
    ++c.boxes[options.classes.names[cls]];
  }
  if (boxes.empty()) ++c.negatives;
  report.add_counts(c);
  return boxes;
}

}  // namespace xyolo::dataset
