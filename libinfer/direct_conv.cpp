// The direct convolution keeps a block of F filters x B output pixels in registers over every tap
// of every channel, reading each input value once per block instead of im2col's copy of the input
// per tap. On xYOLO's first layer (3 -> 2 channels at 256x256) it takes 0.13 ms where im2col + the
// reference GEMM took 1.9 ms (docs/benchmarks.md). The same source is compiled for AVX-512, AVX2 +
// FMA and the build's default (NEON on ARM), chosen once at run time.
#pragma GCC diagnostic ignored "-Wpsabi"  // Vec never crosses a non-inlined call

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>

#if defined(__arm__) && !defined(__aarch64__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

#include "xyolo/infer/kernels.h"

namespace xyolo::infer::kernels {
namespace {

// Output pixels per register block: one 16-float vector, or 8 for maps 8 wide (xYOLO's last
// layers), where 16 would leave half the lanes idle.
constexpr int kBlock = 16;
typedef float Vec16 __attribute__((vector_size(16 * sizeof(float))));
typedef float Vec8 __attribute__((vector_size(8 * sizeof(float))));
typedef float Vec4 __attribute__((vector_size(4 * sizeof(float))));
template <int B>
struct VecFor;  // (an alias template would drop vector_size: GCC ignores it on dependent types)
template <>
struct VecFor<16> {
  using type = Vec16;
};
template <>
struct VecFor<8> {
  using type = Vec8;
};
template <>
struct VecFor<4> {
  using type = Vec4;
};

template <typename V>
__attribute__((always_inline)) inline V load(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// F filters x X blocks of B pixels of accumulators stay in registers over all channels and taps.
// F x X is at least 8, so 8 independent FMA chains hide the FMA latency (with F x X = 4, layer m of
// the float variant ran at half the speed).
template <int F, int K, int B, int X>
__attribute__((always_inline)) inline void conv_rows(const float* padded, int channels,
                                                     int padded_h, int padded_w,
                                                     const float* weights, const float* scale,
                                                     const float* shift, Activation act, float* out,
                                                     int out_h, int out_w, int f0) {
  using Vec = typename VecFor<B>::type;
  static_assert(sizeof(Vec) == B * sizeof(float));
  constexpr int taps = K * K;
  const float* w = weights + size_t(f0) * channels * taps;
  const size_t filter_stride = size_t(channels) * taps;
  for (int y = 0; y < out_h; ++y) {
    for (int x0 = 0; x0 < out_w; x0 += B * X) {
      Vec acc[F][X] = {};
      for (int c = 0; c < channels; ++c) {
        const float* plane = padded + (size_t(c) * padded_h + y) * padded_w + x0;
        const float* wc = w + size_t(c) * taps;
        for (int i = 0; i < K; ++i)
          for (int j = 0; j < K; ++j) {
            Vec src[X];
            for (int x = 0; x < X; ++x) src[x] = load<Vec>(plane + i * padded_w + j + x * B);
            for (int f = 0; f < F; ++f) {
              const float weight = wc[f * filter_stride + i * K + j];
              for (int x = 0; x < X; ++x) acc[f][x] += weight * src[x];
            }
          }
      }
      for (int f = 0; f < F; ++f)
        for (int x = 0; x < X; ++x) {
          const int n = std::min(B, out_w - x0 - x * B);
          if (n <= 0) break;
          float* dst = out + (size_t(f0 + f) * out_h + y) * out_w + x0 + x * B;
          Vec v = acc[f][x] * scale[f0 + f] + shift[f0 + f];
          if (act == Activation::kLeaky) v = v > 0 ? v : .1f * v;
          if (n == B) {
            std::memcpy(dst, &v, sizeof v);
          } else {
            float lanes[B];
            std::memcpy(lanes, &v, sizeof v);
            std::memcpy(dst, lanes, sizeof(float) * n);
          }
        }
    }
  }
}

// Blocks of 8, 4, 2, 1 filters; with fewer filters per block, more pixel blocks side by side.
template <int K, int B>
__attribute__((always_inline)) inline void conv_filters(const float* padded, int channels, int ph,
                                                        int pw, const float* w, const float* scale,
                                                        const float* shift, Activation act,
                                                        float* out, int oh, int ow, int filters) {
  int f = 0;
  for (; f + 8 <= filters; f += 8)
    conv_rows<8, K, B, 1>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f);
  for (; f + 4 <= filters; f += 4)
    conv_rows<4, K, B, 2>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f);
  for (; f + 2 <= filters; f += 2)
    conv_rows<2, K, B, 4>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f);
  for (; f < filters; ++f)
    conv_rows<1, K, B, 4>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f);
}

// MaxB is the widest vector the target has (16 floats for AVX-512, 8 for AVX2, 4 for SSE2 and
// NEON): a wider GCC vector type would be lowered piecewise (the AVX2 path ran 6x slower with
// 16-float vectors).
template <int K, int MaxB>
__attribute__((always_inline)) inline void conv_all(const float* padded, int channels, int ph,
                                                    int pw, const float* w, const float* scale,
                                                    const float* shift, Activation act, float* out,
                                                    int oh, int ow, int filters) {
  if (MaxB >= 16 && ow > 8)
    conv_filters<K, (MaxB >= 16 ? 16 : MaxB)>(padded, channels, ph, pw, w, scale, shift, act, out,
                                              oh, ow, filters);
  else
    conv_filters<K, (MaxB >= 8 ? 8 : MaxB)>(padded, channels, ph, pw, w, scale, shift, act, out, oh,
                                            ow, filters);
}

#define XYOLO_CONV_VARIANT(NAME, TARGET, MAXB)                                                  \
  TARGET void NAME(const float* padded, int channels, int ph, int pw, const float* w, int size, \
                   const float* scale, const float* shift, Activation act, float* out, int oh,  \
                   int ow, int filters) {                                                       \
    if (size == 3)                                                                              \
      conv_all<3, MAXB>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, filters);  \
    else                                                                                        \
      conv_all<1, MAXB>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, filters);  \
  }

#if defined(__x86_64__)
XYOLO_CONV_VARIANT(conv_avx512, __attribute__((target("avx512f,avx512vl,fma"))), 16)
XYOLO_CONV_VARIANT(conv_avx2, __attribute__((target("avx2,fma"))), 8)
#endif
#if defined(__arm__) && !defined(__aarch64__)
// Debian's armhf targets VFPv3 without NEON; the Raspberry Pi's Cortex-A53 has it, checked at run
// time.
XYOLO_CONV_VARIANT(conv_neon, __attribute__((target("fpu=neon-vfpv4"))), 4)
#endif
XYOLO_CONV_VARIANT(conv_default, [[maybe_unused]], 4)

using Variant = void (*)(const float*, int, int, int, const float*, int, const float*, const float*,
                         Activation, float*, int, int, int);

struct Choice {
  const char* name;
  Variant conv;
};

Choice choose() {
  const char* forced = std::getenv("XYOLO_KERNEL");
  const std::string want = forced ? forced : "";
#if defined(__x86_64__)
  __builtin_cpu_init();
  if ((want.empty() || want == "avx512") && __builtin_cpu_supports("avx512f"))
    return {"avx512", conv_avx512};
  if ((want.empty() || want == "avx2" || want == "avx512") && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma"))
    return {"avx2", conv_avx2};
#endif
#if defined(__aarch64__)
  if (want.empty() || want == "neon") return {"neon", conv_default};  // NEON is baseline on AArch64
#elif defined(__arm__)
  if ((want.empty() || want == "neon") && (getauxval(AT_HWCAP) & HWCAP_NEON))
    return {"neon", conv_neon};
#endif
  return {"reference", nullptr};
}

const Choice& chosen() {
  static const Choice choice = choose();
  return choice;
}

std::atomic<bool> forced_reference{false};

}  // namespace

const char* active_kernel() {
  return fast_kernels() ? chosen().name : "reference";
}

bool fast_kernels() {
  return chosen().conv != nullptr && !forced_reference;
}

void use_reference_kernels(bool reference) {
  forced_reference = reference;
}

void pad_planes(const float* in, Shape s, int padding, int pw, std::vector<float>& padded) {
  const int ph = s.h + 2 * padding;
  padded.resize(size_t(s.c) * ph * pw);
  for (int c = 0; c < s.c; ++c) {
    float* plane = padded.data() + size_t(c) * ph * pw;
    std::fill(plane, plane + size_t(padding) * pw, 0.f);
    std::fill(plane + size_t(padding + s.h) * pw, plane + size_t(ph) * pw, 0.f);
    for (int y = 0; y < s.h; ++y) {
      float* row = plane + size_t(y + padding) * pw;
      std::fill(row, row + padding, 0.f);
      std::memcpy(row + padding, in + (size_t(c) * s.h + y) * s.w, sizeof(float) * s.w);
      std::fill(row + padding + s.w, row + pw, 0.f);
    }
  }
}

void conv2d_stride1_fused(const float* in, Shape s, const float* weights, int filters, int size,
                          int padding, const float* scale, const float* shift, Activation act,
                          float* out, Shape o, std::vector<float>& padded) {
  // Zero-padded input, wide enough that the last register block reads inside the buffer.
  const int ph = s.h + 2 * padding;
  constexpr int kWidest = 4 * kBlock;  // the widest pixel block conv_rows reads
  const int pw = ((o.w + kWidest - 1) / kWidest) * kWidest + size - 1;
  pad_planes(in, s, padding, pw, padded);
  chosen().conv(padded.data(), s.c, ph, pw, weights, size, scale, shift, act, out, o.h, o.w,
                filters);
}

}  // namespace xyolo::infer::kernels
