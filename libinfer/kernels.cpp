#include "xyolo/infer/kernels.h"

#include <algorithm>
#include <cstring>

namespace xyolo::infer::kernels {
namespace {

// columns[(c*size + i)*size + j][y*ow + x] = in[c][y*stride - padding + i][x*stride - padding + j]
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

}  // namespace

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

__attribute__((always_inline)) inline void xnor_body(const uint64_t* packed, Shape s,
                                                     const uint64_t* weight_bits, int filters,
                                                     int size, int stride, int padding, int words,
                                                     float* out, Shape o) {
  // Per output pixel: the input words of its taps inside the image, then every filter against them.
  const int taps = size * size;
  std::vector<const uint64_t*> inputs(taps);
  std::vector<int> tap_index(taps);
  const size_t spatial = size_t(o.h) * o.w;
  for (int y = 0; y < o.h; ++y)
    for (int x = 0; x < o.w; ++x) {
      int valid = 0;
      for (int i = 0; i < size; ++i) {
        const int iy = y * stride - padding + i;
        if (iy < 0 || iy >= s.h) continue;
        for (int j = 0; j < size; ++j) {
          const int ix = x * stride - padding + j;
          if (ix < 0 || ix >= s.w) continue;
          inputs[valid] = packed + (size_t(iy) * s.w + ix) * words;
          tap_index[valid++] = i * size + j;
        }
      }
      const size_t pixel = size_t(y) * o.w + x;
      for (int f = 0; f < filters; ++f) {
        const uint64_t* wf = weight_bits + size_t(f) * taps * words;
        int differ = 0;
        for (int t = 0; t < valid; ++t) {
          const uint64_t* a = inputs[t];
          const uint64_t* b = wf + tap_index[t] * words;
          for (int k = 0; k < words; ++k) differ += __builtin_popcountll(a[k] ^ b[k]);
        }
        out[f * spatial + pixel] = float(valid * s.c - 2 * differ);  // padded taps contribute 0
      }
    }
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
  static const bool has_popcnt = (__builtin_cpu_init(), __builtin_cpu_supports("popcnt"));
  if (has_popcnt && fast_kernels())
    return xnor_popcnt(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
#endif
  xnor_body(packed, s, weight_bits, filters, size, stride, padding, words, out, o);
}

}  // namespace xyolo::infer::kernels
