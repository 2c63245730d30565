// The YOLO layer's deltas against values computed by hand from Darknet's forward_yolo_layer.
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
