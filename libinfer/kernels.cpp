#include "xyolo/infer/kernels.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace xyolo::infer::kernels {

void im2col(const float* in, Shape s, int size, int stride, int padding, Shape o, float* columns) {
  const int spatial = o.h * o.w;
  for (int c = 0; c < s.c; ++c)
    for (int i = 0; i < size; ++i)
      for (int j = 0; j < size; ++j) {
        float* row = columns + ((c * size + i) * size + j) * spatial;
        for (int y = 0; y < o.h; ++y) {
          const int iy = y * stride - padding + i;
          float* dst = row + y * o.w;
          if (iy < 0 || iy >= s.h) {
            std::fill(dst, dst + o.w, 0.f);
            continue;
          }
          const float* src = in + (c * s.h + iy) * s.w;
          for (int x = 0; x < o.w; ++x) {
            const int ix = x * stride - padding + j;
            dst[x] = ix >= 0 && ix < s.w ? src[ix] : 0.f;
          }
        }
      }
}

void conv2d(const float* in, Shape s, const float* weights, int filters, int size, int stride,
            int padding, float* out, Shape o, std::vector<float>& columns) {
  const int k = s.c * size * size, spatial = o.h * o.w;
  const float* b = in;
  if (!(size == 1 && stride == 1 && padding == 0)) {
    columns.resize(size_t(k) * spatial);
    im2col(in, s, size, stride, padding, o, columns.data());
    b = columns.data();
  }
  std::memset(out, 0, sizeof(float) * size_t(filters) * spatial);
  for (int f = 0; f < filters; ++f) {
    float* dst = out + size_t(f) * spatial;
    for (int kk = 0; kk < k; ++kk) {
      const float a = weights[size_t(f) * k + kk];
      const float* src = b + size_t(kk) * spatial;
      for (int p = 0; p < spatial; ++p) dst[p] += a * src[p];
    }
  }
}

void pack_signs(const float* in, Shape s, int words, uint64_t* packed) {
  const int spatial = s.h * s.w;
  std::memset(packed, 0, sizeof(uint64_t) * size_t(spatial) * words);
  for (int c = 0; c < s.c; ++c) {
    const float* plane = in + size_t(c) * spatial;
    const uint64_t bit = uint64_t(1) << (c % 64);
    uint64_t* base = packed + c / 64;
    for (int p = 0; p < spatial; ++p)
      if (plane[p] > 0) base[size_t(p) * words] |= bit;
  }
}

namespace {

// Every tap is read from a packed map padded with zero words, without branches; a padded tap then
// adds C - 2 * popcount(w) instead of 0, which is subtracted again for border pixels. Against a
// per-pixel list of valid taps this halved layer m's time.
// K (taps per side) and W (64-bit words per channel vector) are compile-time where they are xYOLO's
// (3 or 1, 1 or 2), so the tap loops unroll; 0 means "given at run time".
template <int K, int W>
__attribute__((always_inline)) inline void xnor_impl(const uint64_t* packed, Shape s,
                                                     const uint64_t* weight_bits, int filters,
                                                     int size_, int stride, int padding, int words_,
                                                     float* out, Shape o) {
  const int size = K ? K : size_, words = W ? W : words_;
  const int taps = size * size, ph = s.h + 2 * padding, pw = s.w + 2 * padding;
  std::vector<uint64_t> map(size_t(ph) * pw * words, 0);
  for (int y = 0; y < s.h; ++y)
    std::memcpy(&map[(size_t(y + padding) * pw + padding) * words],
                packed + size_t(y) * s.w * words, sizeof(uint64_t) * s.w * words);
  std::vector<int> padded_tap(taps);  // C - 2 * popcount(w) of each tap of the current filter
  const size_t spatial = size_t(o.h) * o.w;
  for (int f = 0; f < filters; ++f) {
    const uint64_t* wf = weight_bits + size_t(f) * taps * words;
    for (int t = 0; t < taps; ++t) {
      int ones = 0;
      for (int k = 0; k < words; ++k) ones += __builtin_popcountll(wf[t * words + k]);
      padded_tap[t] = s.c - 2 * ones;
    }
    for (int y = 0; y < o.h; ++y)
      for (int x = 0; x < o.w; ++x) {
        const int top = y * stride, left = x * stride;
        int differ = 0;
        for (int i = 0; i < size; ++i)
          for (int j = 0; j < size; ++j) {
            const uint64_t* a = &map[(size_t(top + i) * pw + left + j) * words];
            const uint64_t* b = wf + (i * size + j) * words;
            for (int k = 0; k < words; ++k) differ += __builtin_popcountll(a[k] ^ b[k]);
          }
        int dot = taps * s.c - 2 * differ;
        const bool border = top < padding || left < padding || top - padding + size > s.h ||
                            left - padding + size > s.w;
        if (border)
          for (int i = 0; i < size; ++i)
            for (int j = 0; j < size; ++j) {
              const int iy = top - padding + i, ix = left - padding + j;
              if (iy < 0 || iy >= s.h || ix < 0 || ix >= s.w) dot -= padded_tap[i * size + j];
            }
        out[f * spatial + size_t(y) * o.w + x] = float(dot);  // padded taps contribute 0
      }
  }
}

__attribute__((always_inline)) inline void xnor_body(const uint64_t* packed, Shape s,
                                                     const uint64_t* weight_bits, int filters,
                                                     int size, int stride, int padding, int words,
                                                     float* out, Shape o) {
  if (size == 3 && words == 1)
    return xnor_impl<3, 1>(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
  if (size == 3 && words == 2)
    return xnor_impl<3, 2>(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
  if (size == 1 && words == 1)
    return xnor_impl<1, 1>(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
  if (size == 1 && words == 2)
    return xnor_impl<1, 2>(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
  xnor_impl<0, 0>(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
}

#if defined(__x86_64__)
// With the popcnt instruction instead of libgcc's table-free fallback: 3x faster on layer m.
__attribute__((target("popcnt"))) void xnor_popcnt(const uint64_t* packed, Shape s,
                                                   const uint64_t* weight_bits, int filters,
                                                   int size, int stride, int padding, int words,
                                                   float* out, Shape o) {
  xnor_body(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
}
#endif

}  // namespace

void xnor_conv2d(const uint64_t* packed, Shape s, const uint64_t* weight_bits, int filters,
                 int size, int stride, int padding, int words, float* out, Shape o) {
#if defined(__x86_64__)
  static const bool has_popcnt = (__builtin_cpu_init(), __builtin_cpu_supports("popcnt") != 0);
  if (has_popcnt && fast_kernels())
    return xnor_popcnt(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
#endif
  xnor_body(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
}

// Darknet's logistic over n values, in a form the compiler vectorises (std::exp is a call per
// value): e^-x = 2^k e^r, k the integer nearest -x log2(e) (rounded by adding 1.5 * 2^23), r = -x -
// k ln(2) (ln(2) in two parts, so that k times the first is exact) within +-ln(2)/2, and e^r by its
// Taylor series to r^6 (the rest is below 1.3e-7 of the value). -x is clamped to +-87, where e^-x
// is still a normal float; beyond it the logistic is 0 or 1 to within 1e-37 either way. It took
// xyolo's two [yolo] layers from 0.038 to 0.004 ms at 384x512 (AVX-512, `xyolo bench --layers`).
#if defined(__x86_64__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void logistic_in_place(float* __restrict values, size_t n) {
  constexpr float kRound = 12582912.f;  // 1.5 * 2^23: float's integers at spacing 1 around it
  constexpr uint32_t kRoundBits = 0x4B400000;
  for (size_t i = 0; i < n; ++i) {
    float x = -values[i];
    x = x < -87.f ? -87.f : x;  // selects, with -fno-trapping-math (libinfer/CMakeLists.txt)
    x = x > 87.f ? 87.f : x;
    const float rounded = x * 1.44269504f + kRound;
    const float k = rounded - kRound;
    const float r = (x - k * .693359375f) + k * 2.12194440e-4f;
    float e = 1.f / 720;
    e = e * r + 1.f / 120;
    e = e * r + 1.f / 24;
    e = e * r + 1.f / 6;
    e = e * r + .5f;
    e = e * r + 1;
    e = e * r + 1;
    uint32_t bits;  // unsigned: a NaN's bits wrap instead of overflowing
    std::memcpy(&bits, &rounded, sizeof bits);
    bits = (bits - kRoundBits + 127) << 23;  // 2^k's exponent field
    float power;
    std::memcpy(&power, &bits, sizeof power);
    values[i] = 1.f / (1.f + e * power);
  }
}

}  // namespace xyolo::infer::kernels
