#include <array>
#include <functional>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "test_support.h"
#include "xyolo/dataset/augment.h"

using namespace xyolo::dataset;
using xyolo::testing::message_of;

namespace {

// A textured 640x480 scene with one white marker rectangle where the box is.
Sample marker_sample(const LabelBox& box) {
  Sample s;
  s.image = cv::Mat(480, 640, CV_8UC3, cv::Scalar(30, 90, 30));
  const cv::Point p1(int(std::lround((box.cx - box.w / 2) * 640)),
                     int(std::lround((box.cy - box.h / 2) * 480)));
  const cv::Point p2(int(std::lround((box.cx + box.w / 2) * 640)),
                     int(std::lround((box.cy + box.h / 2) * 480)));
  cv::rectangle(s.image, cv::Rect(p1, p2), cv::Scalar(255, 255, 255), cv::FILLED);
  s.boxes = {box};
  return s;
}

cv::Rect bright_region(const cv::Mat& image) {
  cv::Mat grey, mask;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, mask, 160, 255, cv::THRESH_BINARY);
  return cv::boundingRect(mask);
}

// No colour effect and no geometry: the output at the marker sample's 640x480, pixel for pixel
// over its input, so an effect turned on can be compared with the source.
AugmentConfig pixel_for_pixel() {
  AugmentConfig config = AugmentConfig{}.geometric_only();
  config.geometric = {0, 0, 1, 1, .3};
  config.output.width = 640, config.output.height = 480;
  return config;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

}  // namespace

TEST(Augment, SameSeedSameOutputOtherSeedOther) {
  const Sample in = marker_sample({0, .5, .5, .2, .2});
  const AugmentConfig config = AugmentConfig::all_effects();
  std::mt19937_64 a(7), b(7), c(8);
  const Sample x = augment(in, config, a), y = augment(in, config, b), z = augment(in, config, c);
  EXPECT_TRUE(same_pixels(x.image, y.image));
  EXPECT_EQ(x.boxes, y.boxes);
  EXPECT_FALSE(same_pixels(x.image, z.image));
  EXPECT_EQ(x.image.size(), cv::Size(256, 256));
}

TEST(Augment, PhotometricEffectsLeaveBoxesUnchanged) {
  AugmentConfig config = AugmentConfig::all_effects();
  config.geometric = {0, 0, 1, 1, 0.3};
  config.output.width = 640, config.output.height = 480;
  const Sample in = marker_sample({1, .3, .6, .1, .25});
  for (uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(seed);
    const Sample out = augment(in, config, rng);
    ASSERT_EQ(out.boxes.size(), 1u);
    EXPECT_NEAR(out.boxes[0].cx, .3, 1e-12);
    EXPECT_NEAR(out.boxes[0].cy, .6, 1e-12);
    EXPECT_NEAR(out.boxes[0].w, .1, 1e-12);
    EXPECT_NEAR(out.boxes[0].h, .25, 1e-12);
    EXPECT_FALSE(same_pixels(out.image, in.image))
        << "seed " << seed << ": every effect at probability 1 changes pixels";
  }
}

TEST(Augment, FlipAndZoomMoveBoxesExactly) {
  AugmentConfig config = AugmentConfig{}.geometric_only();
  config.geometric = {0, 1, 2, 2, 0};  // always flip, zoom 2x about the centre
  config.output.width = 640, config.output.height = 480;
  std::mt19937_64 rng(1);
  const Sample out = augment(marker_sample({0, .4, .55, .1, .1}), config, rng);
  ASSERT_EQ(out.boxes.size(), 1u);
  // Zoom 2 about the centre: x -> (x - .5) * 2 + .5; flip: x -> 1 - x.
  EXPECT_NEAR(out.boxes[0].cx, 1 - ((.4 - .5) * 2 + .5), 1e-12);
  EXPECT_NEAR(out.boxes[0].cy, (.55 - .5) * 2 + .5, 1e-12);
  EXPECT_NEAR(out.boxes[0].w, .2, 1e-12);
  EXPECT_NEAR(out.boxes[0].h, .2, 1e-12);
}

// AlexeyAB's resize (his load_data_detection): the crop's sides move by a draw between
// (r - 1) / 2 of the side outwards and (1 - 1/r) / 2 inwards, left and top by one draw, right and
// bottom by another. A box at the centre gives the crop back: its width is 64 / crop width.
TEST(Augment, ResizeScalesBothAxesAlikeWithinAlexeyABsRange) {
  const auto crops = [](double resize, int count) {
    AugmentConfig config = AugmentConfig{}.geometric_only();
    config.geometric = {0, 0, 1, 1, 0, resize};  // no jitter, flip or zoom
    config.output.width = 640, config.output.height = 480;
    std::mt19937_64 rng(3);
    const Sample centred = marker_sample({0, .5, .5, .1, .1});
    std::vector<std::array<double, 4>> out;  // left, top, width, height of the crop, in px
    for (int i = 0; i < count; ++i) {
      const Sample s = augment(centred, config, rng);
      EXPECT_EQ(s.boxes.size(), 1u);
      if (s.boxes.empty()) return out;
      const LabelBox& b = s.boxes[0];
      const double width = 64 / b.w, height = 48 / b.h;
      out.push_back({320 - b.cx * width, 240 - b.cy * height, width, height});
    }
    return out;
  };
  double leftmost = 1e9, rightmost = -1e9;
  for (const auto& [left, top, width, height] : crops(2, 100)) {
    // r = 2: each side from 320 px out (a pad: zoom out to 1/2) to 160 px in (zoom in to 2).
    EXPECT_GE(left, -320 - 1e-6);
    EXPECT_LE(left, 160 + 1e-6);
    EXPECT_GE(width, 320 - 1e-6);
    EXPECT_LE(width, 1280 + 1e-6);
    EXPECT_NEAR(left / 640, top / 480, 1. / 480 + 1. / 640);  // one draw for both axes
    EXPECT_NEAR(width / 640, height / 480, 2 * (1. / 480 + 1. / 640));
    leftmost = std::min(leftmost, left), rightmost = std::max(rightmost, left);
  }
  EXPECT_LT(leftmost, -280);  // the range is reached at both ends
  EXPECT_GT(rightmost, 120);
  for (const auto& crop : crops(.5, 20)) EXPECT_GE(crop[2], 640 - 1e-6);  // r < 1 only zooms out
  for (const auto& crop : crops(1, 5)) EXPECT_NEAR(crop[2], 640, 1e-9);   // 1: off
}

TEST(Augment, BoxCornersMatchTheTransformedMarker) {
  for (Placement placement : {Placement::kStretch, Placement::kLetterbox, Placement::kDarknet}) {
    AugmentConfig config = AugmentConfig{}.geometric_only();
    config.output.placement = placement;
    config.geometric.min_scale = .8, config.geometric.max_scale = 1.25;
    int checked = 0;
    for (uint64_t seed = 0; seed < 30; ++seed) {
      std::mt19937_64 rng(seed);
      const Sample in =
          marker_sample({0, .3 + .4 * (seed % 5) / 4.0, .35 + .3 * (seed % 3) / 2.0, .15, .2});
      const Sample out = augment(in, config, rng);
      if (out.boxes.size() != 1) continue;
      const cv::Rect marker = bright_region(out.image);
      const LabelBox& b = out.boxes[0];
      const double x1 = (b.cx - b.w / 2) * 256, x2 = (b.cx + b.w / 2) * 256;
      const double y1 = (b.cy - b.h / 2) * 256, y2 = (b.cy + b.h / 2) * 256;
      EXPECT_NEAR(marker.x, x1, 1.0) << "placement " << int(placement) << " seed " << seed;
      EXPECT_NEAR(marker.x + marker.width, x2, 1.0)
          << "placement " << int(placement) << " seed " << seed;
      EXPECT_NEAR(marker.y, y1, 1.0) << "placement " << int(placement) << " seed " << seed;
      EXPECT_NEAR(marker.y + marker.height, y2, 1.0)
          << "placement " << int(placement) << " seed " << seed;
      ++checked;
    }
    EXPECT_GE(checked, 20) << "placement " << int(placement);
  }
}

TEST(Augment, ClipsAndDropsBoxesAndCountsThem) {
  AugmentConfig config = AugmentConfig{}.geometric_only();
  config.geometric = {0, 0, 2, 2, .3};  // zoom 2x: the outer half of the image leaves the frame
  Sample in = marker_sample({0, .5, .5, .1, .1});
  in.boxes = {{0, .5, .5, .1, .1},      // stays
              {0, .24, .5, .1, .1},     // 0.19..0.29 -> -0.12..0.08 at 2x: 40% visible, clipped
              {0, .2, .5, .1, .1},      // 0.15..0.25 -> all outside
              {1, .5, .7, .001, .05}};  // 0.5 px wide at 256: tiny
  AugmentCounts counts;
  std::mt19937_64 rng(1);
  const Sample out = augment(in, config, rng, &counts);
  ASSERT_EQ(out.boxes.size(), 2u);
  EXPECT_NEAR(out.boxes[1].cx - out.boxes[1].w / 2, 0, 1e-12) << "clipped to the image";
  EXPECT_NEAR(out.boxes[1].cx + out.boxes[1].w / 2, .08, 1e-9);
  EXPECT_EQ(counts.boxes_in, 4);
  EXPECT_EQ(counts.boxes_out, 2);
  EXPECT_EQ(counts.dropped_tiny + counts.dropped_invisible, 2);
  EXPECT_EQ(counts.dropped_tiny, 2) << "a box entirely outside keeps 0 px: tiny";
  config.geometric.min_visible = .5;
  AugmentCounts strict;
  std::mt19937_64 rng2(1);
  EXPECT_EQ(augment(in, config, rng2, &strict).boxes.size(), 1u);
  EXPECT_EQ(strict.dropped_invisible, 1) << "40% visible is under min_visible .5";
}

TEST(AugmentConfig, ParsesAndRejectsWithTheLine) {
  const AugmentConfig c = parse_augment_config(
      "output: {width: 320, height: 240, placement: letterbox}\nmotion_blur:\n  probability: 1\n  "
      "max_length: 5\n",
      "a.yaml");
  EXPECT_EQ(c.output.width, 320);
  EXPECT_EQ(c.output.placement, Placement::kLetterbox);
  EXPECT_EQ(c.motion_blur.max_length, 5);
  EXPECT_DOUBLE_EQ(c.photometric.hue, .1) << "absent keys keep their defaults";
  auto error = [](const std::string& text) {
    return message_of<InputError>([&] { parse_augment_config(text, "a.yaml"); });
  };
  EXPECT_EQ(error("shadows:\n  probability: 0.5\n  darkness: 2\n"),
            "a.yaml:3: at shadows.darkness: unknown key 'darkness' (known keys: "
            "schemas/augment-config.schema.json)");
  const std::string p = error("geometric:\n  jitter: 0.2\nsunlight:\n  probability: 1.5\n");
  EXPECT_EQ(p.rfind("a.yaml:4: at sunlight.probability: ", 0), 0u) << p;
  const std::string length = error("motion_blur:\n  min_length: -3\n");
  EXPECT_EQ(length.rfind("a.yaml:2: at motion_blur.min_length: ", 0), 0u) << length;
  EXPECT_NE(error("motion_blur:\n  min_length: 7\n  max_length: 3\n")
                .find("motion_blur.min_length must be at least 1 and at most max_length"),
            std::string::npos);
  EXPECT_NE(error("- 1\n- 2\n").find("a map of sections"), std::string::npos);
  EXPECT_DOUBLE_EQ(
      parse_augment_config("mosaic: {probability: 0.5}\n", "m.yaml").mosaic.probability, .5);
  const std::string mosaic = error("output: {width: 320}\nmosaic:\n  probability: 2\n");
  EXPECT_EQ(mosaic.rfind("a.yaml:3: at mosaic.probability: ", 0), 0u) << mosaic;
  AugmentConfig bad;
  bad.shadows.probability = -0.1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Augment, EachEffectChangesPixelsOnlyWhenOn) {
  const Sample in = marker_sample({0, .5, .5, .2, .2});
  AugmentConfig base = AugmentConfig{}.geometric_only();
  base.geometric = {0, 0, 1, 1, .3};
  std::mt19937_64 plain_rng(3);
  const Sample plain = augment(in, base, plain_rng);
  const std::vector<std::pair<const char*, std::function<void(AugmentConfig&)>>> effects = {
      {"hsv",
       [](AugmentConfig& c) {
         c.photometric.hue = .1, c.photometric.saturation = 1.5, c.photometric.exposure = 1.5;
       }},
      {"brightness/contrast",
       [](AugmentConfig& c) { c.photometric.brightness = .2, c.photometric.contrast = .3; }},
      {"motion blur",
       [](AugmentConfig& c) { c.motion_blur.probability = 1, c.motion_blur.min_length = 5; }},
      {"shadows", [](AugmentConfig& c) { c.shadows.probability = 1; }},
      {"sunlight", [](AugmentConfig& c) { c.sunlight.probability = 1; }},
      {"noise", [](AugmentConfig& c) { c.photometric.noise = .05; }}};
  for (const auto& [name, turn_on] : effects) {
    AugmentConfig on = base;
    turn_on(on);
    int changed = 0;
    for (uint64_t seed = 0; seed < 5; ++seed) {
      std::mt19937_64 rng(seed);
      const Sample out = augment(in, on, rng);
      changed += !same_pixels(out.image, plain.image);
      EXPECT_EQ(out.boxes, plain.boxes) << name;
    }
    EXPECT_GE(changed, 4) << name << " at probability 1 changes the image";
  }
  std::mt19937_64 rng(9);
  EXPECT_TRUE(same_pixels(augment(in, base, rng).image, plain.image))
      << "every effect off: the same pixels";
}

TEST(Augment, IntoPlanesAreTheImageOverTwoFiftyFive) {
  const Sample in = marker_sample({0, .4, .5, .2, .3});
  const AugmentConfig config = AugmentConfig::all_effects();
  for (uint64_t seed = 0; seed < 4; ++seed) {
    std::mt19937_64 a(seed), b(seed);
    AugmentCounts counts_a, counts_b;
    const Sample image = augment(in, config, a, &counts_a);
    std::vector<float> planes(size_t(3) * 256 * 256, -1.f);
    const std::vector<LabelBox> boxes = augment_into(in, config, b, planes.data(), &counts_b);
    EXPECT_EQ(boxes, image.boxes);
    EXPECT_EQ(counts_a.boxes_out, counts_b.boxes_out);
    int different = 0;
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x < 256; ++x)
        for (int c = 0; c < 3; ++c)  // planes R, G, B; the image B, G, R
          different += planes[(size_t(c) * 256 + y) * 256 + x] !=
                       image.image.at<cv::Vec3b>(y, x)[2 - c] * (1.f / 255);
    EXPECT_EQ(different, 0) << "seed " << seed;
  }
}

TEST(Augment, DarknetDistortTurnsHueAndScalesSaturationAndValue) {
  const auto distorted = [](cv::Vec3b bgr, double hue, double saturation, double exposure) {
    cv::Mat m(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2]));
    darknet_distort(m, hue, saturation, exposure);
    return m.at<cv::Vec3b>(0, 0);
  };
  EXPECT_EQ(distorted({10, 100, 200}, 0, 1, 1), cv::Vec3b(10, 100, 200)) << "identity";
  EXPECT_EQ(distorted({0, 0, 255}, 1.0 / 3, 1, 1), cv::Vec3b(0, 255, 0)) << "red + 120 deg: green";
  EXPECT_EQ(distorted({0, 0, 255}, -1.0 / 3, 1, 1), cv::Vec3b(255, 0, 0)) << "red - 120 deg: blue";
  EXPECT_EQ(distorted({10, 100, 200}, 0, 1, 2), cv::Vec3b(20, 200, 255)) << "value x2, clipped";
  EXPECT_EQ(distorted({90, 90, 90}, 0.25, 1.5, 1), cv::Vec3b(90, 90, 90)) << "grey has no hue";
  // Saturation x 0.5: each channel halfway to the maximum (V kept, V - min halved).
  EXPECT_EQ(distorted({0, 100, 200}, 0, 0.5, 1), cv::Vec3b(100, 150, 200));
}

TEST(Augment, ShadowsDarkenTheValueAndKeepHueAndSaturation) {
  AugmentConfig config = pixel_for_pixel();
  config.shadows.probability = 1;
  const Sample in = marker_sample({0, .5, .5, .2, .2});  // field green (30, 90, 30), a white marker
  int darker = 0;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    std::mt19937_64 rng(seed);
    const Sample out = augment(in, config, rng);
    for (int y = 0; y < 480; y += 7)
      for (int x = 0; x < 640; x += 7) {
        const cv::Vec3b a = in.image.at<cv::Vec3b>(y, x), b = out.image.at<cv::Vec3b>(y, x);
        ASSERT_LE(b[1], a[1]) << "a shadow never brightens";
        // Every channel times the same factor (up to rounding): hue and saturation stay.
        const double k = double(b[1]) / a[1];
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(b[c], a[c] * k, 1.0) << x << "," << y;
        darker += b[1] + 5 < a[1];
      }
  }
  EXPECT_GT(darker, 500) << "the shadows cover part of the field";
}

TEST(Augment, SunlightBrightensWarmAndClipsTheHighlights) {
  AugmentConfig config = pixel_for_pixel();
  config.sunlight.probability = 1;
  config.sunlight.min_gain = config.sunlight.max_gain = 1.5;  // beyond white where it peaks
  const Sample in = marker_sample({0, .5, .5, .2, .2});
  int clipped = 0, lit = 0;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    std::mt19937_64 rng(seed);
    const Sample out = augment(in, config, rng);
    for (int y = 0; y < 480; y += 5)
      for (int x = 0; x < 640; x += 5) {
        const cv::Vec3b a = in.image.at<cv::Vec3b>(y, x), b = out.image.at<cv::Vec3b>(y, x);
        const int db = b[0] - a[0], dg = b[1] - a[1], dr = b[2] - a[2];
        ASSERT_GE(std::min({db, dg, dr}), 0) << "sunlight never darkens";
        if (b[2] < 255 && b[1] < 255 && b[0] < 255 && dr > 10) {
          ++lit;  // warm: red gains most, blue least
          ASSERT_GE(dr + 1, dg);
          ASSERT_GE(dg + 1, db);
        }
        clipped += b[2] == 255 && a[2] < 255;
      }
  }
  EXPECT_GT(lit, 100);
  EXPECT_GT(clipped, 20) << "overexposure clips at white";
}

namespace {

// Sample k of a mosaic: 512x512 of its own colour with a white square at [192, 320) on both
// axes, which halving to 256x256 maps exactly onto [96, 160) (no blended edge pixels).
Sample mosaic_part(int k) {
  Sample s;
  s.image = cv::Mat(512, 512, CV_8UC3, cv::Scalar(20 + 50 * k, 200 - 40 * k, 60 + 30 * k));
  cv::rectangle(s.image, cv::Rect(192, 192, 128, 128), cv::Scalar::all(255), cv::FILLED);
  s.boxes = {{k % 2, .5, .5, .25, .25}};
  return s;
}

// The RGB planes' pixel (x, y) as 8-bit B, G, R.
cv::Vec3b pixel_of(const std::vector<float>& planes, int x, int y, int W, int H) {
  cv::Vec3b v;
  for (int c = 0; c < 3; ++c)
    v[2 - c] = uchar(std::lround(255 * planes[(size_t(c) * H + y) * W + x]));
  return v;
}

}  // namespace

// AlexeyAB's mosaic without jitter: quadrant k is sample k's colour and white only, its square
// where his shifts put it (the top-left quadrant holds sample 0's bottom-right part), and each
// box is exactly the white pixels of its quadrant.
TEST(Augment, MosaicQuadrantsHoldTheirSamplesPartsAndBoxes) {
  AugmentConfig config = AugmentConfig{}.geometric_only();
  config.geometric = {0, 0, 1, 1, 0};  // no jitter or flip; keep any box of 1 px or more
  Sample parts[4] = {mosaic_part(0), mosaic_part(1), mosaic_part(2), mosaic_part(3)};
  const Sample* samples[4] = {&parts[0], &parts[1], &parts[2], &parts[3]};
  const cv::Scalar means[4] = {cv::mean(parts[0].image), cv::mean(parts[1].image),
                               cv::mean(parts[2].image), cv::mean(parts[3].image)};
  const cv::Scalar* mean_of[4] = {&means[0], &means[1], &means[2], &means[3]};
  std::set<int> cuts_x;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    std::mt19937_64 rng(seed);
    std::vector<float> planes(size_t(3) * 256 * 256, -1.f);
    cv::Point cut;
    AugmentCounts counts;
    const std::vector<LabelBox> boxes =
        mosaic_into(samples, mean_of, config, rng, planes.data(), &counts, &cut);
    ASSERT_TRUE(cut.x >= 51 && cut.x <= 204 && cut.y >= 51 && cut.y <= 204) << cut;
    cuts_x.insert(cut.x);
    EXPECT_EQ(counts.boxes_in, 4);
    EXPECT_EQ(counts.boxes_out, int(boxes.size()));
    for (int k = 0; k < 4; ++k) {
      const bool right = k % 2 == 1, lower = k >= 2;
      const cv::Rect quadrant(right ? cut.x : 0, lower ? cut.y : 0, right ? 256 - cut.x : cut.x,
                              lower ? 256 - cut.y : cut.y);
      const cv::Vec3b colour = parts[k].image.at<cv::Vec3b>(0, 0);
      cv::Mat white = cv::Mat::zeros(256, 256, CV_8U);
      int foreign = 0;
      for (int y = quadrant.y; y < quadrant.br().y; ++y)
        for (int x = quadrant.x; x < quadrant.br().x; ++x) {
          const cv::Vec3b v = pixel_of(planes, x, y, 256, 256);
          if (v == cv::Vec3b(255, 255, 255))
            white.at<uchar>(y, x) = 255;
          else
            foreign += v != colour;
        }
      EXPECT_EQ(foreign, 0) << "seed " << seed << " quadrant " << k;
      // Sample k's square [96, 160) moved by AlexeyAB's offset: cut - 256 towards the left or
      // top quadrants, cut towards the right or bottom ones (no fill, so no shift).
      const int dx = right ? cut.x : cut.x - 256, dy = lower ? cut.y : cut.y - 256;
      const cv::Rect expected = cv::Rect(96 + dx, 96 + dy, 64, 64) & quadrant;
      EXPECT_EQ(cv::boundingRect(white), expected) << "seed " << seed << " quadrant " << k;
      int in_quadrant = 0;
      for (const LabelBox& b : boxes) {
        const cv::Rect box(int(std::lround((b.cx - b.w / 2) * 256)),
                           int(std::lround((b.cy - b.h / 2) * 256)), int(std::lround(b.w * 256)),
                           int(std::lround(b.h * 256)));
        if ((box & quadrant).area() == 0) continue;
        ++in_quadrant;
        EXPECT_EQ(box, expected) << "seed " << seed << " quadrant " << k;
        EXPECT_EQ(b.cls, k % 2);
      }
      EXPECT_EQ(in_quadrant, expected.area() > 0 ? 1 : 0) << "seed " << seed << " quadrant " << k;
    }
  }
  EXPECT_GE(cuts_x.size(), 6u) << "the cut is drawn";
}

// Fill left by the placement is skipped: letterboxed 2:1 samples have grey bands 64 px high
// above and below; each quadrant's rows next to the cut show picture, not fill, wherever the
// quadrant is taller than the band.
TEST(Augment, MosaicShiftsPastTheFill) {
  AugmentConfig config = AugmentConfig{}.geometric_only();
  config.geometric = {0, 0, 1, 1, 0};
  config.output.placement = Placement::kLetterbox;
  Sample wide;
  wide.image = cv::Mat(256, 512, CV_8UC3, cv::Scalar(10, 160, 40));
  const Sample* samples[4] = {&wide, &wide, &wide, &wide};
  const cv::Scalar mean = cv::mean(wide.image);
  const cv::Scalar* means[4] = {&mean, &mean, &mean, &mean};
  int checked = 0, filled = 0;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    std::mt19937_64 rng(seed);
    std::vector<float> planes(size_t(3) * 256 * 256);
    cv::Point cut;
    mosaic_into(samples, means, config, rng, planes.data(), nullptr, &cut);
    const cv::Vec3b picture(10, 160, 40);
    if (256 - cut.y >= 64) {  // the upper quadrants' last row
      EXPECT_EQ(pixel_of(planes, 0, cut.y - 1, 256, 256), picture) << "seed " << seed;
      EXPECT_EQ(pixel_of(planes, 255, cut.y - 1, 256, 256), picture) << "seed " << seed;
      ++checked;
    }
    if (cut.y >= 64) {  // the lower quadrants' first row
      EXPECT_EQ(pixel_of(planes, 0, cut.y, 256, 256), picture) << "seed " << seed;
      EXPECT_EQ(pixel_of(planes, 255, cut.y, 256, 256), picture) << "seed " << seed;
      ++checked;
    }
    // The upper quadrants start at picture row 192 - cut.y: fill above 64, where the quadrant
    // is taller than the picture's part below the band's edge.
    if (cut.y > 128) {
      EXPECT_EQ(pixel_of(planes, 0, 0, 256, 256), cv::Vec3b(127, 127, 127)) << "seed " << seed;
      ++filled;
    }
  }
  EXPECT_GE(checked, 12);
  EXPECT_GE(filled, 1) << "some cut leaves fill in view";
}
