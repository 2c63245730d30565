#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "infer_support.h"
#include "xyolo/infer/detector.h"

using namespace xyolo::infer;

namespace {

// A [yolo] layer on a 2x2 grid with one anchor (8x16 px) and 2 classes, on a 32x32 input.
YoloLayer small_layer() {
  const Cfg cfg = parse_cfg("[yolo]\nmask=0\nanchors=8,16\nclasses=2\nnum=1\n", "t.cfg");
  YoloLayer l(cfg.sections[0]);
  l.plan({{7, 2, 2}});
  return l;
}

float logit(float p) {
  return std::log(p / (1 - p));
}

}  // namespace

TEST(Decode, DarknetsBoxFormulaAndThreshold) {
  YoloLayer l = small_layer();
  std::vector<float> raw(7 * 4, 0.f), out(raw.size());
  const int spatial = 4;
  // Cell (i=1, j=0): x .25, y .75, w, h = anchor x e^0.5, obj .9, class 1 .8.
  auto set = [&](int entry, int cell, float v) { raw[entry * spatial + cell] = v; };
  for (int cell = 0; cell < 4; ++cell) set(4, cell, logit(.1f));  // objectness below the threshold
  set(0, 1, logit(.25f));
  set(1, 1, logit(.75f));
  set(2, 1, .5f);
  set(3, 1, .5f);
  set(4, 1, logit(.9f));
  set(5, 1, logit(.2f));
  set(6, 1, logit(.8f));
  l.forward({raw.data()}, out.data());
  std::vector<Candidate> candidates;
  decode_yolo(l, out.data(), 32, 32, .25f, candidates);
  ASSERT_EQ(candidates.size(), 1u);
  const Candidate& c = candidates[0];
  const float cx = (1 + .25f) / 2, cy = (0 + .75f) / 2, w = std::exp(.5f) * 8 / 32,
              h = std::exp(.5f) * 16 / 32;
  EXPECT_NEAR(c.box.x1, cx - w / 2, 1e-6);
  EXPECT_NEAR(c.box.y2, cy + h / 2, 1e-6);
  EXPECT_NEAR(c.probabilities[1], .9f * .8f, 1e-6);
  EXPECT_EQ(c.probabilities[0], 0) << ".9 x .2 = .18 is below .25";
  const auto d = to_detections(candidates, .25f, 64, 32, 32, 32, false);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].cls, 1);
  EXPECT_NEAR(d[0].box.x1, (cx - w / 2) * 64, 1e-4) << "stretched back to a 64x32 image";
}

TEST(Decode, NmsPerClassKeepsTheBest) {
  std::vector<Candidate> c(3);
  c[0] = {{.1f, .1f, .3f, .3f}, .9f, {.8f, .0f}};
  c[1] = {{.11f, .1f, .31f, .3f}, .95f, {.9f, .4f}};  // overlaps c[0]
  c[2] = {{.6f, .6f, .7f, .7f}, .9f, {.7f, .0f}};
  nms_per_class(c, 2, .45f);
  EXPECT_EQ(c[0].probabilities[0], 0) << "suppressed by the better c[1]";
  EXPECT_FLOAT_EQ(c[1].probabilities[0], .9f);
  EXPECT_FLOAT_EQ(c[1].probabilities[1], .4f) << "other classes are independent";
  EXPECT_FLOAT_EQ(c[2].probabilities[0], .7f);
  std::vector<Candidate> keep = {c[0], c[1]};
  keep[0].probabilities = {.8f, 0};
  nms_per_class(keep, 2, 1.f);
  EXPECT_FLOAT_EQ(keep[0].probabilities[0], .8f) << "nms 1 keeps every box";
}

TEST(PrepareInput, NetworkSizedIsExactAndLetterboxRoundTrips) {
  std::vector<uint8_t> rgb(4 * 4 * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = uint8_t(i * 5);
  std::vector<float> input(3 * 16);
  prepare_input(rgb.data(), 4, 4, 4, 4, false, input.data());
  EXPECT_FLOAT_EQ(input[0], 0);
  EXPECT_FLOAT_EQ(input[16 + 1], rgb[3 + 1] / 255.f) << "plane G, pixel (1, 0)";
  std::vector<uint8_t> grey(8 * 4 * 3, 200);
  prepare_input(grey.data(), 8, 4, 4, 4, true, input.data());
  EXPECT_FLOAT_EQ(input[0], .5f) << "letterbox bars are grey 0.5";
  EXPECT_FLOAT_EQ(input[4 * 1 + 1], 200 / 255.f) << "the image sits in rows 1..2";
  // A box over the whole letterboxed image maps back to the whole 8x4 image.
  std::vector<Candidate> c = {{{0, .25f, 1, .75f}, .9f, {.9f}}};
  const auto d = to_detections(c, .25f, 8, 4, 4, 4, true);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].box.x1, 0, 1e-5);
  EXPECT_NEAR(d[0].box.y1, 0, 1e-5);
  EXPECT_NEAR(d[0].box.x2, 8, 1e-5);
  EXPECT_NEAR(d[0].box.y2, 4, 1e-5);
}

// The robot's form of detect: packed RGB, RGBA and padded rows give the same boxes; frames it
// cannot use give a status, no boxes and no exception; `out` keeps its buffer between frames.
TEST(DetectFrame, LayoutsStatusesAndNoThrow) {
  Network net = Network::from_cfg(parse_cfg(xyolo::testing::xyolo_cfg_text(true), "x.cfg"));
  xyolo::testing::randomize(net, 5);
  Detector detector(std::move(net));
  const int w = 300, h = 200;
  std::mt19937 rng(3);
  std::vector<uint8_t> rgb(size_t(w) * h * 3), rgba(size_t(w) * h * 4),
      padded(size_t(w * 3 + 17) * h);
  for (auto& v : rgb) v = uint8_t(rng());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        const uint8_t v = c < 3 ? rgb[(size_t(y) * w + x) * 3 + c] : uint8_t(rng());
        rgba[(size_t(y) * w + x) * 4 + c] = v;
        if (c < 3) padded[size_t(y) * (w * 3 + 17) + x * 3 + c] = v;
      }
  std::vector<Detection> packed, alpha, strided;
  ASSERT_EQ(detector.detect({rgb.data(), w, h}, packed), DetectStatus::kOk);
  ASSERT_FALSE(packed.empty()) << "random weights find something at 0.25";
  ASSERT_EQ(detector.detect({rgba.data(), w, h, 4}, alpha), DetectStatus::kOk);
  ASSERT_EQ(detector.detect({padded.data(), w, h, 3, size_t(w * 3 + 17)}, strided),
            DetectStatus::kOk);
  ASSERT_EQ(alpha.size(), packed.size());
  ASSERT_EQ(strided.size(), packed.size());
  for (size_t i = 0; i < packed.size(); ++i) {
    EXPECT_EQ(alpha[i].confidence, packed[i].confidence);
    EXPECT_EQ(strided[i].box.x1, packed[i].box.x1);
  }
  EXPECT_EQ(detector.detect(rgb.data(), w, h).size(), packed.size()) << "the older form agrees";

  const Detection* buffer = packed.data();
  ASSERT_EQ(detector.detect({rgb.data(), w, h}, packed), DetectStatus::kOk);
  EXPECT_EQ(packed.data(), buffer) << "the same frame again refills the same buffer";

  const std::pair<Frame, DetectStatus> bad[] = {
      {{nullptr, w, h}, DetectStatus::kNoPixels},
      {{rgb.data(), 0, h}, DetectStatus::kBadSize},
      {{rgb.data(), w, -3}, DetectStatus::kBadSize},
      {{rgb.data(), 40000, 2}, DetectStatus::kBadSize},
      {{rgb.data(), w, h, 3, size_t(w * 3 - 1)}, DetectStatus::kBadSize},
      {{rgb.data(), w, h, 1}, DetectStatus::kUnsupportedChannels},
      {{rgb.data(), w, h, 2}, DetectStatus::kUnsupportedChannels}};
  for (const auto& [frame, status] : bad) {
    std::vector<Detection> out(3);
    EXPECT_EQ(detector.detect(frame, out), status) << to_string(status);
    EXPECT_TRUE(out.empty());
  }
  EXPECT_THROW(detector.detect(nullptr, w, h), std::invalid_argument);
}
