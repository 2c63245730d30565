#include "colour_pass.h"

#include <algorithm>
#include <vector>

#if defined(__x86_64__) && defined(__GNUC__)
#define XYOLO_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#else
#define XYOLO_AVX2_CLONE
#endif

namespace xyolo::dataset {
namespace {

// Darknet's distort_image (src/image.c: rgb_to_hsv, saturation and value scaled, hue shifted with
// wrap, hsv_to_rgb) on rows of B, G, R, without its final clamp. hsv_to_rgb is written in its
// sector-free form, channel n = V - V S clamp(min(k, 4 - k), 0, 1) with k = (n + 6 H) mod 6: the
// same arithmetic without branches, so the loop vectorises.
inline void distort_rows(float* __restrict b, float* __restrict g, float* __restrict r, int n,
                         float hue, float saturation, float exposure) {
  const float turn = 6 * hue;
  const auto channel = [](float offset, float h, float v, float vs) {
    float k = offset + h;
    k = k >= 6 ? k - 6 : k;
    return v - vs * std::min(std::max(std::min(k, 4 - k), 0.f), 1.f);
  };
  for (int x = 0; x < n; ++x) {
    const float R = r[x], G = g[x], B = b[x];
    const float M = std::max(R, std::max(G, B)), C = M - std::min(R, std::min(G, B));
    const float inverse = 1 / (C > 0 ? C : 1.f);  // grey: every difference is 0, so H = 0
    float h = M == R ? (G - B) * inverse : M == G ? 2 + (B - R) * inverse : 4 + (R - G) * inverse;
    h = h < 0 ? h + 6 : h;
    h += turn;
    h = h >= 6 ? h - 6 : h;
    h = h < 0 ? h + 6 : h;
    const float v = M * exposure, vs = C * saturation * exposure;  // V S = C / M x M
    r[x] = channel(5, h, v, vs);
    g[x] = channel(3, h, v, vs);
    b[x] = channel(1, h, v, vs);
  }
}

// One image row: 8-bit planes in, float rows out (rounded to 8-bit levels, times `scale`). Every
// loop vectorises (checked with -fopt-info-vec); cloned for AVX2's 8 lanes against the SSE2
// baseline's 4.
XYOLO_AVX2_CLONE void colour_row(const uchar* const source[3], int n, const ColourPlan& p, int y,
                                 float* const row[3], float scale) {
  float* __restrict b = row[0];
  float* __restrict g = row[1];
  float* __restrict r = row[2];
  const auto each_channel = [&](auto&& f) { f(b, 0), f(g, 1), f(r, 2); };
  each_channel([&](float* __restrict v, int c) {
    const uchar* __restrict in = source[c];
    for (int x = 0; x < n; ++x) v[x] = in[x];
  });
  if (!p.keep.empty()) {
    const float* __restrict keep = p.keep.ptr<float>(y);
    each_channel([&](float* __restrict v, int) {
      for (int x = 0; x < n; ++x) v[x] *= keep[x];
    });
  }
  if (!p.light.empty()) {
    const float* __restrict light = p.light.ptr<float>(y);
    each_channel([&](float* __restrict v, int c) {
      const float warmth = p.warmth[c];
      for (int x = 0; x < n; ++x) v[x] += light[x] * warmth;
    });
  }
  if (p.hsv) distort_rows(b, g, r, n, p.hue, p.saturation, p.exposure);
  // Darknet's constrain_image; sunlight beyond white is clipped here, after the exposure scaling.
  const float gain = p.gain, offset = 127.5f * (1 - gain) + p.shift;
  each_channel([&](float* __restrict v, int) {
    for (int x = 0; x < n; ++x) v[x] = std::min(std::max(v[x], 0.f), 255.f) * gain + offset;
  });
  if (!p.noise[0].empty()) {
    const float amount = p.noise_scale;
    each_channel([&](float* __restrict v, int c) {
      const float* __restrict noise = p.noise[c].ptr<float>(y);
      for (int x = 0; x < n; ++x) v[x] += amount * noise[x];
    });
  }
  // Rounded to the nearest 8-bit level (ties to even) by adding and removing 1.5 x 2^23, where a
  // float's last bit is worth 1 (portable, and it vectorises on SSE2 too).
  constexpr float kRound = 12582912.f;
  each_channel([&](float* __restrict v, int) {
    for (int x = 0; x < n; ++x)
      v[x] = (std::min(std::max(v[x], 0.f), 255.f) + kRound - kRound) * scale;
  });
}

}  // namespace

void apply_colour(const cv::Mat& bgr, const ColourPlan& plan, float* rgb_planes) {
  CV_Assert(bgr.type() == CV_8UC3);
  cv::Mat in[3];
  cv::split(bgr, in);
  const int w = bgr.cols;
  const size_t plane = size_t(w) * bgr.rows;
  for (int y = 0; y < bgr.rows; ++y) {
    const uchar* const source[3] = {in[0].ptr(y), in[1].ptr(y), in[2].ptr(y)};
    float* const row[3] = {rgb_planes + 2 * plane + size_t(y) * w,  // B is the third plane
                           rgb_planes + plane + size_t(y) * w, rgb_planes + size_t(y) * w};
    colour_row(source, w, plan, y, row, 1.f / 255);
  }
}

void apply_colour(const cv::Mat& bgr, const ColourPlan& plan, cv::Mat& out) {
  const int w = bgr.cols, h = bgr.rows;
  std::vector<float> planes(size_t(3) * w * h);
  apply_colour(bgr, plan, planes.data());
  const size_t plane = size_t(w) * h;
  const std::vector<cv::Mat> bgr_planes = {cv::Mat(h, w, CV_32F, planes.data() + 2 * plane),
                                           cv::Mat(h, w, CV_32F, planes.data() + plane),
                                           cv::Mat(h, w, CV_32F, planes.data())};
  cv::Mat merged;
  cv::merge(bgr_planes, merged);
  merged.convertTo(out, CV_8UC3, 255);  // levels / 255 x 255 round back to the levels
}

}  // namespace xyolo::dataset
