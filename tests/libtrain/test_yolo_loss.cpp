// The YOLO layer's deltas against values computed by hand from Darknet's forward_yolo_layer.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "xyolo/train/yolo_loss.h"

using namespace xyolo::train;
using namespace xyolo::infer;

namespace {

// A [yolo] layer on a 2x2 grid of a 64x64 input, 2 classes.
YoloLayer layer(const char* mask, float ignore = .7f) {
  const std::string text =
      std::string("[yolo]\nmask=") + mask +
      "\nanchors=8,8, 32,32\nclasses=2\nnum=2\nignore_thresh=" + std::to_string(ignore) + "\n";
  YoloLayer l(parse_cfg(text, "t.cfg").sections[0]);
  const int anchors = int(l.mask.size());
  l.plan({{anchors * 7, 2, 2}});
  return l;
}

// Every anchor at every cell: x, y = .5, raw w, h = wh, objectness .2, classes .3 and .6.
std::vector<float> output(int anchors, float wh = 0) {
  std::vector<float> out(size_t(anchors) * 7 * 4);
  for (int n = 0; n < anchors; ++n)
    for (int p = 0; p < 4; ++p) {
      const float values[7] = {.5f, .5f, wh, wh, .2f, .3f, .6f};
      for (int e = 0; e < 7; ++e) out[size_t(n * 7 + e) * 4 + p] = values[e];
    }
  return out;
}

float at(const std::vector<float>& v, int n, int entry, int cell) {
  return v[size_t(n * 7 + entry) * 4 + cell];
}

}  // namespace

TEST(YoloLoss, ResponsibleAnchorBoxObjectnessAndClassDeltas) {
  const YoloLayer l = layer("1");
  const std::vector<float> out = output(1);
  // A: class 1, exactly anchor 1's shape (0.5 of 64 px) -> cell (0, 0). B: 0.1 wide, best matched
  // by anchor 0, which is not in this layer's mask -> no positive deltas here.
  const std::vector<std::vector<TruthBox>> truths = {
      {{1, .3f, .3f, .5f, .5f}, {0, .8f, .8f, .1f, .1f}}};
  std::vector<float> d(out.size(), 0.f);
  const YoloStats s = yolo_loss(l, out.data(), 1, truths, 64, 64, d.data());
  // scale = 2 - .25 = 1.75; tx = .3 * 2 - 0 = .6: delta_x = 1.75 * (.6 - .5) = .175; tw = log(.5 *
  // 64 / 32) = 0.
  EXPECT_NEAR(at(d, 0, 0, 0), -.175f, 1e-6);
  EXPECT_NEAR(at(d, 0, 1, 0), -.175f, 1e-6);
  EXPECT_NEAR(at(d, 0, 2, 0), 0, 1e-6);
  EXPECT_NEAR(at(d, 0, 4, 0), -(1 - .2f), 1e-6) << "objectness 1 - o at the responsible anchor";
  EXPECT_NEAR(at(d, 0, 5, 0), .3f, 1e-6) << "class 0: 0 - .3, negated";
  EXPECT_NEAR(at(d, 0, 6, 0), -.4f, 1e-6) << "class 1: 1 - .6, negated";
  for (int cell = 1; cell < 4; ++cell) {
    EXPECT_NEAR(at(d, 0, 4, cell), .2f, 1e-6) << "no object: 0 - o, negated (cell " << cell << ")";
    EXPECT_EQ(at(d, 0, 0, cell), 0.f);
    EXPECT_EQ(at(d, 0, 5, cell), 0.f);
  }
  EXPECT_NEAR(s.cost, 2 * .175 * .175 + .8 * .8 + .3 * .3 + .4 * .4 + 3 * .2 * .2, 1e-5);
  EXPECT_EQ(s.count, 1);
  // The prediction at cell 0 is (.25, .25, .5, .5): IoU with A = .2025 / .2975.
  EXPECT_NEAR(s.avg_iou, .2025f / .2975f, 1e-5);
}

TEST(YoloLoss, IgnoreThresholdAndASecondTruthInTheSameCell) {
  // Anchor 0's predictions are 0.5 wide too (raw w = log 4): at cell 0 it overlaps truth A with
  // IoU 1 > .7, so its objectness gets no delta though it is not responsible.
  const YoloLayer l = layer("0,1");
  std::vector<float> out = output(2);
  for (int p = 0; p < 4; ++p)
    out[size_t(0 * 7 + 2) * 4 + p] = out[size_t(0 * 7 + 3) * 4 + p] = std::log(4.f);
  const std::vector<std::vector<TruthBox>> truths = {
      {{1, .25f, .25f, .5f, .5f}, {0, .3f, .2f, .5f, .5f}}};
  std::vector<float> d(out.size(), 0.f);
  yolo_loss(l, out.data(), 1, truths, 64, 64, d.data());
  EXPECT_EQ(at(d, 0, 4, 0), 0.f) << "anchor 0, cell 0: ignored";
  EXPECT_NEAR(at(d, 1, 4, 0), -.8f, 1e-6) << "anchor 1 is responsible for both";
  // The second truth (class 0) finds class deltas set: only its own class becomes 1 - o.
  EXPECT_NEAR(at(d, 1, 5, 0), -(1 - .3f), 1e-6);
  EXPECT_NEAR(at(d, 1, 6, 0), -(1 - .6f), 1e-6) << "the first truth's class delta stays";
  // Its box deltas replace the first's: tx = .3 * 2 - 0 = .6, ty = .2 * 2 = .4, scale 1.75.
  EXPECT_NEAR(at(d, 1, 0, 0), -1.75f * (.6f - .5f), 1e-6);
  EXPECT_NEAR(at(d, 1, 1, 0), -1.75f * (.4f - .5f), 1e-6);
}

TEST(YoloLoss, NoTruthsAndTheTruthListEnd) {
  const YoloLayer l = layer("1");
  const std::vector<float> out = output(1);
  std::vector<float> d(out.size(), 0.f);
  // Darknet's truth list ends at the first x == 0: the box after it is never seen.
  const YoloStats s = yolo_loss(
      l, out.data(), 1, {{{0, 0, .5f, .2f, .2f}, {1, .3f, .3f, .5f, .5f}}}, 64, 64, d.data());
  EXPECT_EQ(s.count, 0);
  EXPECT_NEAR(s.cost, 4 * .2 * .2, 1e-6);
  EXPECT_NEAR(s.avg_noobj, .2f, 1e-6);
  for (int cell = 0; cell < 4; ++cell) EXPECT_NEAR(at(d, 0, 4, cell), .2f, 1e-6);
  EXPECT_FLOAT_EQ(darknet_iou(0, 0, .5f, .5f, 0, 0, .25f, .25f), .25f);
}

namespace {

// layer() with AlexeyAB's keys appended to its [yolo] section.
YoloLayer layer_with(const char* mask, const std::string& keys) {
  const std::string text = std::string("[yolo]\nmask=") + mask +
                           "\nanchors=8,8, 32,32\nclasses=2\nnum=2\nignore_thresh=.7\n" + keys;
  YoloLayer l(parse_cfg(text, "t.cfg").sections[0]);
  l.plan({{int(l.mask.size()) * 7, 2, 2}});
  return l;
}

}  // namespace

// AlexeyAB's iou_thresh: anchor 0 (8 px, shape IoU .1736 with a 0.3-wide truth) passes .15 and
// learns the truth beside the best anchor 1 (IoU .36); iou_normalizer and obj_normalizer scale
// the box and objectness deltas. Computed by hand from AlexeyAB's forward_yolo_layer.
TEST(YoloLoss, AlexeyABsIouThreshAndNormalizers) {
  const YoloLayer l =
      layer_with("0,1", "iou_thresh=.15\niou_normalizer=.5\nobj_normalizer=2\ncls_normalizer=3\n");
  const std::vector<float> out = output(2);
  std::vector<float> d(out.size(), 0.f);
  const YoloStats s = yolo_loss(l, out.data(), 1, {{{1, .3f, .3f, .3f, .3f}}}, 64, 64, d.data());
  EXPECT_EQ(s.count, 2) << "both anchors learn the truth";
  const float scale = (2 - .09f) * .5f;  // (2 - w h) x iou_normalizer
  EXPECT_NEAR(at(d, 0, 0, 0), -scale * (.6f - .5f), 1e-6);
  EXPECT_NEAR(at(d, 0, 2, 0), -scale * std::log(.3f * 64 / 8), 1e-6);
  EXPECT_NEAR(at(d, 1, 2, 0), -scale * std::log(.3f * 64 / 32), 1e-6);
  for (int n = 0; n < 2; ++n) {
    EXPECT_NEAR(at(d, n, 4, 0), -2 * (1 - .2f), 1e-6) << "obj_normalizer x (1 - o), anchor " << n;
    EXPECT_NEAR(at(d, n, 5, 0), .3f, 1e-6) << "cls_normalizer changes nothing, as in AlexeyAB's";
    EXPECT_NEAR(at(d, n, 6, 0), -.4f, 1e-6);
  }
  EXPECT_NEAR(at(d, 0, 4, 3), 2 * .2f, 1e-6) << "no object: obj_normalizer x (0 - o)";
}

// With iou_thresh < 1, two truths in one cell add their box deltas, which are then divided by the
// cell's classes with a positive delta (AlexeyAB's averages_yolo_deltas); the second truth, of
// another class, sets only its own class.
TEST(YoloLoss, AlexeyABsAccumulatedDeltasAreAveraged) {
  const YoloLayer l = layer_with("1", "iou_thresh=.9\n");
  const std::vector<float> out = output(1);
  std::vector<float> d(out.size(), 0.f);
  yolo_loss(l, out.data(), 1, {{{1, .3f, .3f, .5f, .5f}, {0, .35f, .2f, .5f, .5f}}}, 64, 64,
            d.data());
  // x: 1.75 (.6 - .5) + 1.75 (.7 - .5) = .525; y: 1.75 (.6 - .5) + 1.75 (.4 - .5) = 0; / 2 classes
  EXPECT_NEAR(at(d, 0, 0, 0), -.525f / 2, 1e-6);
  EXPECT_NEAR(at(d, 0, 1, 0), 0, 1e-6);
  EXPECT_NEAR(at(d, 0, 5, 0), -(1 - .3f), 1e-6);
  EXPECT_NEAR(at(d, 0, 6, 0), -(1 - .6f), 1e-6);
}

// scale_x_y: x, y = logistic * s - (s - 1) / 2 (AlexeyAB's forward); w, h stay raw.
TEST(YoloLoss, AlexeyABsScaleXYInTheForward) {
  const YoloLayer l = layer_with("1", "scale_x_y=2\n");
  std::vector<float> in(7 * 4, 0.f), out(in.size());
  in[0] = std::log(3.f);  // logistic .75 -> 1.0
  in[2 * 4] = .7f;        // w
  l.forward({in.data()}, out.data());
  EXPECT_NEAR(out[0], 1.f, 1e-6);
  EXPECT_NEAR(out[1], .5f, 1e-6) << "logistic(0) = .5 stays .5";
  EXPECT_NEAR(out[4], .5f, 1e-6) << "y";
  EXPECT_FLOAT_EQ(out[2 * 4], .7f);
  EXPECT_NEAR(out[4 * 4], .5f, 1e-6) << "objectness is not scaled";
}

namespace {

// The IoU losses' quantities from their papers' definitions, in double: IoU, GIoU, the centre
// distance squared and the enclosing box's diagonal squared (DIoU's terms), CIoU's aspect term v.
// For boxes apart, AlexeyAB's arithmetic takes the intersection as the product of the two
// overlaps, negative or not: signed_iou and the union over the enclosing area with it.
struct Overlap {
  double iou, giou, dist, diag, aspect, signed_iou, signed_union_over_enclosing;
};

Overlap overlap_of(double px, double py, double pw, double ph, const Box& t) {
  const double il = std::max(px - pw / 2, double(t.x - t.w / 2)),
               ir = std::min(px + pw / 2, double(t.x + t.w / 2));
  const double it = std::max(py - ph / 2, double(t.y - t.h / 2)),
               ib = std::min(py + ph / 2, double(t.y + t.h / 2));
  const double inter = std::max(0., ir - il) * std::max(0., ib - it);
  const double uni = pw * ph + double(t.w) * t.h - inter;
  const double signed_inter = (ir - il) * (ib - it);
  const double signed_uni = pw * ph + double(t.w) * t.h - signed_inter;
  const double cw =
      std::max(px + pw / 2, double(t.x + t.w / 2)) - std::min(px - pw / 2, double(t.x - t.w / 2));
  const double ch =
      std::max(py + ph / 2, double(t.y + t.h / 2)) - std::min(py - ph / 2, double(t.y - t.h / 2));
  const double angle = std::atan(double(t.w) / t.h) - std::atan(pw / ph);
  return {inter / uni,
          inter / uni - (cw * ch - uni) / (cw * ch),
          (px - t.x) * (px - t.x) + (py - t.y) * (py - t.y),
          cw * cw + ch * ch,
          4 / (M_PI * M_PI) * angle * angle,
          signed_inter / signed_uni,
          signed_uni / (cw * ch)};
}

// Central differences of one quantity of overlap_of at the prediction p.
Box numeric_gradient(const Box& p, const Box& truth, double Overlap::*quantity) {
  const double e = 1e-5;
  const auto f = [&](double x, double y, double w, double h) {
    return overlap_of(x, y, w, h, truth).*quantity;
  };
  return {float((f(p.x + e, p.y, p.w, p.h) - f(p.x - e, p.y, p.w, p.h)) / (2 * e)),
          float((f(p.x, p.y + e, p.w, p.h) - f(p.x, p.y - e, p.w, p.h)) / (2 * e)),
          float((f(p.x, p.y, p.w + e, p.h) - f(p.x, p.y, p.w - e, p.h)) / (2 * e)),
          float((f(p.x, p.y, p.w, p.h + e) - f(p.x, p.y, p.w, p.h - e)) / (2 * e))};
}

Box sum(const Box& a, const Box& b) {
  return {a.x + b.x, a.y + b.y, a.w + b.w, a.h + b.h};
}

void expect_near(const Box& got, const Box& want, const std::string& what) {
  const float tolerance = 2e-3f * std::max({1.f, std::abs(want.x), std::abs(want.y),
                                            std::abs(want.w), std::abs(want.h)});
  EXPECT_NEAR(got.x, want.x, tolerance) << what << ": x";
  EXPECT_NEAR(got.y, want.y, tolerance) << what << ": y";
  EXPECT_NEAR(got.w, want.w, tolerance) << what << ": w";
  EXPECT_NEAR(got.h, want.h, tolerance) << what << ": h";
}

}  // namespace

// AlexeyAB's dx_box_iou against the losses' definitions, differentiated numerically. Its x and y
// parts are the derivatives of IoU and GIoU; its w and h parts twice theirs ("we do not divide by
// 2"). DIoU's term -d/c (d the centre distance squared, c the enclosing diagonal squared) adds
// -d'/c - d c'/c^2 to x and y, where the derivative has +d c'/c^2: AlexeyAB's sign, kept; to w
// and h it adds the derivative, d c'/c^2. CIoU adds alpha v's derivative, alpha constant, without
// the factor 1 / (w^2 + h^2), as in the CIoU paper. Boxes that overlap, with no edges level (where
// the edges' subgradient and a central difference disagree), and boxes apart, where GIoU keeps
// only its enclosing term, with AlexeyAB's signed intersection.
TEST(YoloLoss, AlexeyABsIouLossDirectionsAgainstTheirDefinitions) {
  const Box truth{.5f, .5f, .3f, .2f};
  for (const Box& p : {Box{.55f, .46f, .25f, .31f}, Box{.42f, .57f, .4f, .15f},
                       Box{.61f, .52f, .2f, .25f}, Box{.1f, .1f, .1f, .1f}}) {
    const std::string at = "box at " + std::to_string(p.x) + ", " + std::to_string(p.y);
    const Box iou = numeric_gradient(p, truth, &Overlap::iou);
    const Box giou = numeric_gradient(p, truth, &Overlap::giou);
    const Box dist = numeric_gradient(p, truth, &Overlap::dist);
    const Box diag = numeric_gradient(p, truth, &Overlap::diag);
    const Box aspect = numeric_gradient(p, truth, &Overlap::aspect);
    const Overlap o = overlap_of(p.x, p.y, p.w, p.h, truth);
    const float d = float(o.dist), c = float(o.diag);
    const Box distance{-dist.x / c - d * diag.x / (c * c), -dist.y / c - d * diag.y / (c * c),
                       d * diag.w / (c * c), d * diag.h / (c * c)};
    const float alpha = float(o.aspect / (1 - o.signed_iou + o.aspect + 1e-6));
    const float unscale = p.w * p.w + p.h * p.h;  // the factor the paper drops
    const Box shape{0, 0, -alpha * unscale * aspect.w, -alpha * unscale * aspect.h};
    const Box iou_part{iou.x, iou.y, 2 * iou.w, 2 * iou.h};
    if (o.iou > 0) {
      expect_near(iou_loss_direction(p, truth, IouLoss::iou), iou_part, "iou, " + at);
      expect_near(iou_loss_direction(p, truth, IouLoss::giou),
                  {giou.x, giou.y, 2 * giou.w, 2 * giou.h}, "giou, " + at);
      expect_near(iou_loss_direction(p, truth, IouLoss::diou), sum(iou_part, distance),
                  "diou, " + at);
      expect_near(iou_loss_direction(p, truth, IouLoss::ciou), sum(sum(iou_part, distance), shape),
                  "ciou, " + at);
    } else {  // apart: only the extra terms
      expect_near(iou_loss_direction(p, truth, IouLoss::diou), distance, "diou, " + at);
      expect_near(iou_loss_direction(p, truth, IouLoss::ciou), sum(distance, shape), "ciou, " + at);
      const Box q = numeric_gradient(p, truth, &Overlap::signed_union_over_enclosing);
      const Box enclosing{q.x, q.y, 2 * q.w, 2 * q.h};
      expect_near(iou_loss_direction(p, truth, IouLoss::giou), enclosing, "giou, " + at);
      EXPECT_GT(iou_loss_direction(p, truth, IouLoss::diou).x, 0) << "towards the truth";
    }
  }
}

// In the layer, an IoU loss's box deltas are the direction above times iou_normalizer (no
// 2 - w h scale), w and h through exp (AlexeyAB's delta_yolo_box), bounded by max_delta;
// objectness and classes are as with mse.
TEST(YoloLoss, AlexeyABsIouLossInTheLayer) {
  const TruthBox truth{1, .3f, .3f, .4f, .6f};
  const float raw_w = .2f;
  const std::vector<float> out = output(1, raw_w);
  // Cell (0, 0) of the 2x2 grid, anchor 1 (32 px of 64): the prediction of output().
  const Box predicted{.5f / 2, .5f / 2, std::exp(raw_w) * .5f, std::exp(raw_w) * .5f};
  const Box direction = iou_loss_direction(predicted, {.3f, .3f, .4f, .6f}, IouLoss::ciou);
  for (const char* keys : {"iou_loss=ciou\niou_normalizer=.5\n",
                           "iou_loss=ciou\niou_normalizer=.5\nmax_delta=.01\n"}) {
    const YoloLayer l = layer_with("1", keys);
    const float bound = l.max_delta;
    std::vector<float> d(out.size(), 0.f);
    const YoloStats stats = yolo_loss(l, out.data(), 1, {{truth}}, 64, 64, d.data());
    // AlexeyAB's reported cost: iou_normalizer x (1 - IoU) for the one truth, plus the squared
    // objectness and class deltas (entries 4-6 of every anchor at every cell).
    double not_box = 0;
    for (int cell = 0; cell < 4; ++cell)
      for (int e = 4; e < 7; ++e) not_box += double(at(d, 0, e, cell)) * at(d, 0, e, cell);
    const float iou =
        darknet_iou(predicted.x, predicted.y, predicted.w, predicted.h, .3f, .3f, .4f, .6f);
    EXPECT_NEAR(stats.cost, .5 * (1 - iou) + not_box, 1e-5) << keys;
    const auto expected = [&](float v) { return -std::clamp(.5f * v, -bound, bound); };
    EXPECT_NEAR(at(d, 0, 0, 0), expected(direction.x), 1e-6) << keys;
    EXPECT_NEAR(at(d, 0, 1, 0), expected(direction.y), 1e-6) << keys;
    EXPECT_NEAR(at(d, 0, 2, 0), expected(direction.w * std::exp(raw_w)), 1e-6) << keys;
    EXPECT_NEAR(at(d, 0, 3, 0), expected(direction.h * std::exp(raw_w)), 1e-6) << keys;
    EXPECT_NEAR(at(d, 0, 4, 0), -(1 - .2f), 1e-6) << "objectness as with mse";
    EXPECT_NEAR(at(d, 0, 6, 0), -.4f, 1e-6) << "class 1 as with mse";
  }
  EXPECT_GT(std::abs(.5f * direction.x), .01f) << "the second case's bound is exercised";
  // GIoU's cost takes 1 - GIoU: the IoU less the enclosing box's uncovered share.
  std::vector<float> d(out.size(), 0.f);
  const YoloStats stats =
      yolo_loss(layer_with("1", "iou_loss=giou\n"), out.data(), 1, {{truth}}, 64, 64, d.data());
  double not_box = 0;
  for (int cell = 0; cell < 4; ++cell)
    for (int e = 4; e < 7; ++e) not_box += double(at(d, 0, e, cell)) * at(d, 0, e, cell);
  const Box& p = predicted;
  const float iou = darknet_iou(p.x, p.y, p.w, p.h, .3f, .3f, .4f, .6f);
  const float inter = (std::min(p.x + p.w / 2, .5f) - std::max(p.x - p.w / 2, .1f)) *
                      (std::min(p.y + p.h / 2, .6f) - std::max(p.y - p.h / 2, 0.f));
  const float uni = p.w * p.h + .4f * .6f - inter;
  const float enclose = (std::max(p.x + p.w / 2, .5f) - std::min(p.x - p.w / 2, .1f)) *
                        (std::max(p.y + p.h / 2, .6f) - std::min(p.y - p.h / 2, 0.f));
  EXPECT_NEAR(inter / uni, iou, 1e-6) << "the boxes as drawn";
  EXPECT_GT(enclose, uni) << "the enclosing box adds area";
  EXPECT_NEAR(stats.cost, .75 * (1 - (iou - (enclose - uni) / enclose)) + not_box, 1e-5);
}

// The keys as a cfg gives them: AlexeyAB's iou_normalizer default (.75) only with an IoU loss,
// and one error naming the key for what we do not have.
TEST(YoloLoss, AlexeyABsIouLossKeys) {
  EXPECT_EQ(layer_with("1", "").iou_loss, IouLoss::mse);
  EXPECT_FLOAT_EQ(layer_with("1", "").iou_normalizer, 1);
  EXPECT_EQ(layer_with("1", "iou_loss=giou\n").iou_loss, IouLoss::giou);
  EXPECT_FLOAT_EQ(layer_with("1", "iou_loss=ciou\n").iou_normalizer, .75f);
  EXPECT_FLOAT_EQ(layer_with("1", "iou_loss=ciou\niou_normalizer=.07\n").iou_normalizer, .07f);
  layer_with("1", "nms_kind=greedynms\nbeta_nms=.6\nresize=1.5\n");  // yolov4-tiny's keys
  for (const auto& [keys, message] :
       {std::pair<const char*, const char*>{"iou_loss=siou\n", "iou_loss=siou is not one of"},
        {"nms_kind=diounms\n", "nms_kind=diounms is not supported"},
        {"max_delta=0\n", "max_delta must be positive"}}) {
    try {
      layer_with("1", keys);
      ADD_FAILURE() << keys << " must be refused";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("t.cfg:"), std::string::npos) << "names the file";
    }
  }
}
