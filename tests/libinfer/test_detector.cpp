#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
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

// xYOLO with random weights: every anchor passes 0.25, the decoding's worst case.
Detector random_xyolo_detector() {
  Network net = Network::from_cfg(parse_cfg(xyolo::testing::xyolo_cfg_text(true), "x.cfg"));
  xyolo::testing::randomize(net, 5);
  return Detector(std::move(net));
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
  Candidates candidates;
  decode_yolo(l, out.data(), 32, 32, .25f, candidates);
  ASSERT_EQ(candidates.size(), 1u);
  EXPECT_EQ(candidates.classes, 2);
  const Box& box = candidates.boxes[0];
  const float cx = (1 + .25f) / 2, cy = (0 + .75f) / 2, w = std::exp(.5f) * 8 / 32,
              h = std::exp(.5f) * 16 / 32;
  EXPECT_NEAR(box.x1, cx - w / 2, 1e-6);
  EXPECT_NEAR(box.y2, cy + h / 2, 1e-6);
  EXPECT_NEAR(candidates.probabilities_of(0)[1], .9f * .8f, 1e-6);
  EXPECT_EQ(candidates.probabilities_of(0)[0], 0) << ".9 x .2 = .18 is below .25";
  const auto d = to_detections(candidates, .25f, 64, 32, 32, 32, false);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].cls, 1);
  EXPECT_NEAR(d[0].box.x1, (cx - w / 2) * 64, 1e-4) << "stretched back to a 64x32 image";

  set(6, 1, logit(.25f));  // objectness .9 passes, but no class entry does (.9 x .25 < .25)
  l.forward({raw.data()}, out.data());
  candidates.clear();
  decode_yolo(l, out.data(), 32, 32, .25f, candidates);
  EXPECT_EQ(candidates.size(), 0u) << "a box no class entry survives in is not decoded";
}

TEST(Decode, NmsPerClassKeepsTheBest) {
  Candidates c(2);
  const auto add = [&](Box box, float objectness, float p0, float p1) {
    float* p = c.add(box, objectness);
    p[0] = p0, p[1] = p1;
  };
  add({.1f, .1f, .3f, .3f}, .9f, .8f, .0f);
  add({.11f, .1f, .31f, .3f}, .95f, .9f, .4f);  // overlaps the first
  add({.6f, .6f, .7f, .7f}, .9f, .7f, .0f);
  Candidates all = c;
  nms_per_class(c, .45f);
  EXPECT_EQ(c.probabilities_of(0)[0], 0) << "suppressed by the better second";
  EXPECT_FLOAT_EQ(c.probabilities_of(1)[0], .9f);
  EXPECT_FLOAT_EQ(c.probabilities_of(1)[1], .4f) << "other classes are independent";
  EXPECT_FLOAT_EQ(c.probabilities_of(2)[0], .7f);
  nms_per_class(all, 1.f);
  EXPECT_FLOAT_EQ(all.probabilities_of(0)[0], .8f) << "nms 1 keeps every box";
}

namespace {

// Darknet's do_nms_sort as it is written (box.c): per class, a stable sort by probability, then
// every later box compared with each box that is still standing.
void darknet_nms(Candidates& c, float nms) {
  for (int k = 0; k < c.classes; ++k) {
    std::vector<size_t> order(c.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return c.probabilities_of(a)[k] > c.probabilities_of(b)[k];
    });
    for (size_t i = 0; i < order.size(); ++i) {
      if (c.probabilities_of(order[i])[k] == 0) continue;
      for (size_t j = i + 1; j < order.size(); ++j)
        if (iou(c.boxes[order[i]], c.boxes[order[j]]) > nms) c.probabilities_of(order[j])[k] = 0;
    }
  }
}

// `n` boxes in clusters (so that NMS has work), 3 classes, some probabilities 0 and some tied.
Candidates random_candidates(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  Candidates c(3);
  for (size_t i = 0; i < n; ++i) {
    const float cx = float(rng() % 6) / 6 + .05f * u(rng),
                cy = float(rng() % 6) / 6 + .05f * u(rng);
    const float w = .05f + .2f * u(rng), h = .05f + .2f * u(rng);
    float* p = c.add({cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2}, u(rng));
    for (int k = 0; k < 3; ++k) p[k] = rng() % 4 == 0 ? 0.f : float(rng() % 50) / 50;
  }
  return c;
}

}  // namespace

TEST(Decode, NmsEqualsDarknetsAllPairsAndItsCapKeepsDarknetsFirst) {
  for (const uint32_t seed : {1u, 2u, 3u}) {
    const Candidates input = random_candidates(400, seed);
    for (const float nms : {.3f, .45f, .7f}) {
      Candidates ours = input, theirs = input;
      nms_per_class(ours, nms);
      darknet_nms(theirs, nms);
      ASSERT_EQ(ours.probabilities, theirs.probabilities) << "seed " << seed << " nms " << nms;

      // Capped at 5 a class: Darknet's survivors, the 5 best of each class.
      Candidates capped = input;
      nms_per_class(capped, nms, 5);
      for (int k = 0; k < 3; ++k) {
        std::vector<std::pair<float, size_t>> survivors;
        for (size_t i = 0; i < input.size(); ++i)
          if (theirs.probabilities_of(i)[k] > 0)
            survivors.push_back({-theirs.probabilities_of(i)[k], i});
        std::stable_sort(survivors.begin(), survivors.end(),
                         [](auto& a, auto& b) { return a.first < b.first; });
        ASSERT_GT(survivors.size(), 5u) << "the test needs more than the cap";
        size_t kept = 0;
        for (size_t i = 0; i < input.size(); ++i) kept += capped.probabilities_of(i)[k] > 0;
        EXPECT_EQ(kept, 5u);
        for (size_t r = 0; r < 5; ++r)
          EXPECT_GT(capped.probabilities_of(survivors[r].second)[k], 0) << "class " << k;
      }
    }
  }
}

TEST(Decode, KeepMostConfidentCutsTheLeastConfident) {
  std::vector<Detection> d = {{0, .3f, {}}, {1, .9f, {}}, {0, .5f, {}}, {1, .1f, {}}};
  std::vector<Detection> uncut = d;
  keep_most_confident(uncut, 0);
  EXPECT_EQ(uncut.size(), 4u) << "0: no cap";
  keep_most_confident(uncut, 4);
  EXPECT_EQ(uncut[0].confidence, .3f) << "no cut, the order is kept";
  keep_most_confident(d, 2);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].confidence, .9f);
  EXPECT_EQ(d[1].confidence, .5f);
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
  Candidates c(1);
  c.add({0, .25f, 1, .75f}, .9f)[0] = .9f;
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
  Detector detector = random_xyolo_detector();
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

// Every allocation of this test binary goes through here; only those made while a test counts
// are counted.
namespace {
std::atomic<long> allocations{0};
thread_local bool counting = false;

void* counted_malloc(size_t bytes, size_t alignment = 0) {
  if (counting) ++allocations;
  void* p = alignment
                ? std::aligned_alloc(alignment, (bytes + alignment - 1) / alignment * alignment)
                : std::malloc(bytes ? bytes : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(size_t bytes) {
  return counted_malloc(bytes);
}
void* operator new[](size_t bytes) {
  return counted_malloc(bytes);
}
void* operator new(size_t bytes, std::align_val_t a) {
  return counted_malloc(bytes, size_t(a));
}
void* operator new[](size_t bytes, std::align_val_t a) {
  return counted_malloc(bytes, size_t(a));
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, size_t, std::align_val_t) noexcept {
  std::free(p);
}

TEST(DetectFrame, AllocatesNothingPerFrameOnceTheCallersBufferHasGrown) {
  Detector detector = random_xyolo_detector();
  const int w = 320, h = 240;
  std::mt19937 rng(9);
  std::vector<std::vector<uint8_t>> frames(3, std::vector<uint8_t>(size_t(w) * h * 3));
  for (auto& f : frames)
    for (auto& v : f) v = uint8_t(rng());
  // Random weights: every anchor a candidate at .25, the decoding's worst case.
  for (const Thresholds t : {Thresholds{}, Thresholds{.25f, .45f, 0}, Thresholds{.005f, 1, 0}}) {
    std::vector<Detection> out;
    for (const auto& f : frames)
      ASSERT_EQ(detector.detect({f.data(), w, h}, out, t), DetectStatus::kOk);
    size_t most = 0;
    for (const auto& f : frames)
      detector.detect({f.data(), w, h}, out, t), most = std::max(most, out.size());
    ASSERT_GT(most, 0u);
    out.reserve(most * 4);  // the count before the cut is at most classes x max_detections
    allocations = 0;
    counting = true;
    for (int round = 0; round < 3; ++round)
      for (const auto& f : frames) detector.detect({f.data(), w, h}, out, t);
    counting = false;
    EXPECT_EQ(allocations.load(), 0)
        << "thresholds " << t.confidence << "/" << t.nms << "/" << t.max_detections;
    if (t.max_detections > 0) EXPECT_LE(out.size(), size_t(t.max_detections));
  }
}
