// The direct convolution keeps a block of F filters x B output pixels in registers over every tap
// of every channel, reading each input value once per block instead of im2col's copy of the input
// per tap. On xYOLO's first layer (3 -> 2 channels at 256x256) it takes 0.13 ms where im2col + the
// reference GEMM took 1.9 ms (docs/benchmarks.md). The same source is compiled for AVX-512, AVX2 +
// FMA and the build's default (NEON on ARM), chosen once at run time.
#pragma GCC diagnostic ignored "-Wpsabi"  // Vec never crosses a non-inlined call

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

#if defined(__arm__) && !defined(__aarch64__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

#include "xyolo/infer/kernels.h"
#include "xyolo/infer/simd.h"

namespace xyolo::infer::kernels {
namespace {

// Output pixels per register block: one 16-float vector, or 8 for maps 8 wide (xYOLO's last
// layers), where 16 would leave half the lanes idle.
constexpr int kBlock = 16;
constexpr int kFilterRow = 16;  // the filter-vectorised path pads its rows to a multiple of this
using simd::Vec16, simd::Vec8, simd::Vec4, simd::load, simd::shifted;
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

// F filters x X blocks of B pixels of accumulators stay in registers over all channels and taps.
// F x X is at least 8, so 8 independent FMA chains hide the FMA latency (with F x X = 4, layer m of
// the float variant ran at half the speed).
// On AVX-512 (B = 16) a 3x3 kernel row loads its X + 1 vectors once and shifts them in registers
// for taps 1 and 2: loading each tap's vectors (as the other targets do) made every load cross a
// cache line, and the loads, not the multiply-adds, bounded xYOLO's first two layers (3 -> 2
// filters at 256x256 took 0.127 ms a frame, now 0.077; 2 -> 4 at 128x128 0.041, now 0.021; the
// wider layers did not move; docs/benchmarks.md). This reads B floats past a row's last block:
// conv2d_stride1_fused pads the rows for it. Columns x_begin .. x_end - 1 of every row, in steps
// of X blocks (the last step may reach past x_end: computed, stored up to out_w).
template <int F, int K, int B, int X>
__attribute__((always_inline)) inline void conv_rows(const float* padded, int channels,
                                                     int padded_h, int padded_w,
                                                     const float* weights, const float* scale,
                                                     const float* shift, Activation act, float* out,
                                                     int out_h, int out_w, int f0, int x_begin,
                                                     int x_end) {
  using Vec = typename VecFor<B>::type;
  static_assert(sizeof(Vec) == B * sizeof(float));
  constexpr int taps = K * K;
  constexpr bool kShift = (B == 16 || B == 8) && K == 3;
  const float* w = weights + size_t(f0) * channels * taps;
  const size_t filter_stride = size_t(channels) * taps;
  for (int y = 0; y < out_h; ++y) {
    for (int x0 = x_begin; x0 < x_end; x0 += B * X) {
      Vec acc[F][X] = {};
      for (int c = 0; c < channels; ++c) {
        const float* plane = padded + (size_t(c) * padded_h + y) * padded_w + x0;
        const float* wc = w + size_t(c) * taps;
        for (int i = 0; i < K; ++i) {
          Vec row[X + 1];
          if constexpr (kShift)
            for (int x = 0; x <= X; ++x) row[x] = load<Vec>(plane + i * padded_w + x * B);
          for (int j = 0; j < K; ++j) {
            Vec src[X];
            for (int x = 0; x < X; ++x) {
              if constexpr (!kShift)
                src[x] = load<Vec>(plane + i * padded_w + j + x * B);
              else if (j == 0)
                src[x] = row[x];
              else if (j == 1)
                src[x] = shifted<1>(row[x], row[x + 1], std::make_index_sequence<B>());
              else
                src[x] = shifted<2>(row[x], row[x + 1], std::make_index_sequence<B>());
            }
            for (int f = 0; f < F; ++f) {
              const float weight = wc[f * filter_stride + i * K + j];
              for (int x = 0; x < X; ++x) acc[f][x] += weight * src[x];
            }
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

// One row's columns for F filters: steps of X blocks of B pixels (kRest false), then (kRest true)
// the rest in fewer blocks, the last of them a block of 8 where at most 8 pixels are left
// (AVX-512), so that a row the steps do not divide computes less than a block more than it
// stores: 288x384's maps are 144, 72 and 36 wide, which whole steps computed as 192, 128 and 64
// columns. The rest runs in a function of its own (conv2d_stride1_fused calls both): its
// instances inlined beside the steps' made every layer of 256x256, which has no rest, 2-7% slower.
template <int F, int K, int B, int X, bool kRest>
__attribute__((always_inline)) inline void conv_row_steps(const float* padded, int channels, int ph,
                                                          int pw, const float* w,
                                                          const float* scale, const float* shift,
                                                          Activation act, float* out, int oh,
                                                          int ow, int f) {
  int steps_end = ow / (B * X) * (B * X);
  const int rest = ow - steps_end;
  constexpr bool kHalfTail = B == 16;
  const bool half_tail = kHalfTail && rest % B != 0 && rest % B <= 8;
  int blocks = half_tail ? rest / B : (rest + B - 1) / B;
  // A row shorter than a step is one step (18 wide as 16 + 8 took 1.2x); a rest of nearly a
  // step, one more.
  if (steps_end == 0 || blocks == X) steps_end = ow, blocks = 0;
  if constexpr (!kRest) {
    conv_rows<F, K, B, X>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f, 0,
                          steps_end);
    return;
  }
  const int blocks_end = std::min(ow, steps_end + blocks * B);
  if constexpr (X > 1)
    if (blocks == 1)
      conv_rows<F, K, B, 1>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f,
                            steps_end, blocks_end);
  if constexpr (X > 2)
    if (blocks == 2)
      conv_rows<F, K, B, 2>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f,
                            steps_end, blocks_end);
  if constexpr (X > 3)
    if (blocks == 3)
      conv_rows<F, K, B, 3>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f,
                            steps_end, blocks_end);
  if constexpr (kHalfTail)
    if (half_tail && blocks_end < ow)
      conv_rows<F, K, 8, 1>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow, f,
                            blocks_end, ow);
}

// Blocks of 8, 4, 2, 1 filters; with fewer filters per block, more pixel blocks side by side.
// Rows of 4 pixel blocks or more first take 4 filters x 4 blocks, rows of 2-3 blocks 8 x 2: 16
// accumulators, for which each input vector and weight is read once per 4 or 2 multiply-adds,
// against once per 1 for an 8 x 1 block.
template <int K, int B, bool kRest>
__attribute__((always_inline)) inline void conv_filters(const float* padded, int channels, int ph,
                                                        int pw, const float* w, const float* scale,
                                                        const float* shift, Activation act,
                                                        float* out, int oh, int ow, int filters) {
  int f = 0;
  const int row_blocks = (ow + B - 1) / B;
  if (row_blocks >= 4)
    for (; f + 4 <= filters; f += 4)
      conv_row_steps<4, K, B, 4, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                        f);
  else if (row_blocks >= 2)
    for (; f + 8 <= filters; f += 8)
      conv_row_steps<8, K, B, 2, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                        f);
  for (; f + 8 <= filters; f += 8)
    conv_row_steps<8, K, B, 1, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                      f);
  for (; f + 4 <= filters; f += 4)
    conv_row_steps<4, K, B, 2, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                      f);
  for (; f + 2 <= filters; f += 2)
    conv_row_steps<2, K, B, 4, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                      f);
  for (; f < filters; ++f)
    conv_row_steps<1, K, B, 4, kRest>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,
                                      f);
}

// MaxB is the widest vector the target has (16 floats for AVX-512, 8 for AVX2, 4 for SSE2 and
// NEON): a wider GCC vector type would be lowered piecewise (the AVX2 path ran 6x slower with
// 16-float vectors).
template <int K, int MaxB, bool kRest>
__attribute__((always_inline)) inline void conv_all(const float* padded, int channels, int ph,
                                                    int pw, const float* w, const float* scale,
                                                    const float* shift, Activation act, float* out,
                                                    int oh, int ow, int filters) {
  if (MaxB >= 16 && ow > 8)
    conv_filters<K, (MaxB >= 16 ? 16 : MaxB), kRest>(padded, channels, ph, pw, w, scale, shift, act,
                                                     out, oh, ow, filters);
  else
    conv_filters<K, (MaxB >= 8 ? 8 : MaxB), kRest>(padded, channels, ph, pw, w, scale, shift, act,
                                                   out, oh, ow, filters);
}

// The shuffles' masks: int vectors of V's lanes, the type V's comparisons give.
template <typename V, int L, int Rounds>
struct TransposeMasks {
  decltype(V{} < V{}) round[Rounds][2];  // per round: the low and the high output of a pair
  TransposeMasks() {
    constexpr int P = L / 2;
    for (int r = 0; r + 1 < Rounds; ++r)  // lane bit L/4, L/8, ... swapped with pixel bit P/2, ...
      for (int k = 0; k < L; ++k) {
        const int bit = (L / 2) >> r, from_high = (k & bit) ? L : 0;
        round[r][0][k] = (k & ~bit) + from_high, round[r][1][k] = (k | bit) + from_high;
      }
    for (int k = 0; k < L; ++k) {  // lane bit 1, and lanes (p.. f1 f0) -> (f0 p..)
      const int f0 = k / P, p = k % P;
      round[Rounds - 1][0][k] = ((p & 1) ? L : 0) + ((p >> 1) << 2) + f0;
      round[Rounds - 1][1][k] = round[Rounds - 1][0][k] + 2;
    }
  }
};

// Lane k of the result: a[mask[k]] for mask[k] < L, else b[mask[k] - L]. GCC has a builtin for
// it; clang has none with a mask known only at run time, so there (the fuzzers' builds) lane by
// lane.
template <int L, typename V, typename M>
__attribute__((always_inline)) inline V shuffle_two(V a, V b, M mask) {
#if defined(__clang__)
  V r;
  for (int k = 0; k < L; ++k) r[k] = mask[k] < L ? a[mask[k]] : b[mask[k] - L];
  return r;
#else
  return __builtin_shuffle(a, b, mask);
#endif
}

// Stores an L-filter x P-pixel tile (L = 2P: 16 x 8 on AVX-512, 8 x 4 on AVX2), r[p] holding
// pixel p's L filters, as each filter's P pixels (dst + l * plane): rounds of two-source shuffles,
// each swapping a bit of the pixel index with a bit of the lane index between vector pairs (the
// last also puts each vector's lanes in the order filter-pair-then-pixel), then two P-float stores
// per vector. Storing lane by lane took 128 scalar stores a 16 x 8 tile, about a tenth of an 8x8
// map's 3x3 layer on AVX-512 (docs/benchmarks.md).
template <typename V, int L, int P>
__attribute__((always_inline)) inline void store_transposed(V r[P], float* dst, size_t plane) {
  static_assert(L == 2 * P && (P == 8 || P == 4));
  constexpr int rounds = P == 8 ? 3 : 2;
  static const TransposeMasks<V, L, rounds> masks;
  for (int round = 0, step = P / 2; round < rounds; ++round, step /= 2)
    for (int v = 0; v < P; ++v) {
      if (v & step) continue;
      const V low = shuffle_two<L>(r[v], r[v + step], masks.round[round][0]);
      const V high = shuffle_two<L>(r[v], r[v + step], masks.round[round][1]);
      r[v] = low, r[v + step] = high;
    }
  for (int m = 0; m < P; ++m) {  // r[m]: filter 2m's P pixels, then filter 2m + 1's
    const char* lanes = reinterpret_cast<const char*>(&r[m]);  // bytes: any object's may be read
    std::memcpy(dst + size_t(2 * m) * plane, lanes, P * sizeof(float));
    std::memcpy(dst + size_t(2 * m + 1) * plane, lanes + P * sizeof(float), P * sizeof(float));
  }
}

// The filter-vectorised path, for layers of 16 filters or more: a vector holds L filters of one
// output pixel, and NV such vectors x P pixels stay in registers over every channel and tap; each
// input value is broadcast once for NV multiply-adds, each weight vector loaded once for P. The
// pixel-vectorised path above leaves half of AVX-512's lanes idle on an 8-wide map, and oneDNN,
// which vectorises over filters, was 2-3x faster on such layers (docs/benchmarks.md). Weights are
// pack_filter_major's blocks of 16 filters; NV x L filters span half a block, one, or two. Of the
// layer's `filters`, those of the group's lanes past the last are computed (on zero weights) and
// not stored.
// Pixels `begin` .. `end` - 1: of every row (x), where a block may reach past the row's end into
// its padding (padded to a multiple of kFilterRow), computed and not stored; or, kAcrossRows, of
// the map in row-major order, in blocks that may span rows (a block past `end` repeats the
// last pixel, not stored), so that a block size need not divide the row.
template <int L, int NV, int P, int K, bool kAcrossRows>
__attribute__((always_inline)) inline void conv_filter_group(const float* padded, int channels,
                                                             int ph, int pw, const float* packed,
                                                             const float* scale, const float* shift,
                                                             Activation act, float* out, int oh,
                                                             int ow, int filters, int block0,
                                                             int begin, int end) {
  using Vec = typename VecFor<L>::type;
  static_assert((NV * L) % (kFilterBlock / 2) == 0);  // whole blocks, or a half one at the end
  constexpr int taps = K * K, per_block = kFilterBlock / L;
  const size_t block_stride = size_t(channels) * taps * kFilterBlock, plane = size_t(ph) * pw;
  const size_t pixels = size_t(oh) * ow;
  const int f0 = block0 * kFilterBlock;
  const float* group = packed + size_t(block0) * block_stride;
  std::ptrdiff_t tap_offset[taps];  // tap (i, j)'s input: i rows down, j columns on
  for (int t = 0; t < taps; ++t) tap_offset[t] = std::ptrdiff_t(t / K) * pw + t % K;
  int lanes[NV];  // of each vector, the lanes that are filters of the layer
  Vec a[NV], b[NV];
  for (int v = 0; v < NV; ++v) {
    lanes[v] = std::clamp(filters - (f0 + v * L), 0, L);
    float scale_v[L] = {}, shift_v[L] = {};  // a partial vector's scale and shift end early
    std::copy_n(scale + f0 + v * L, lanes[v], scale_v);
    std::copy_n(shift + f0 + v * L, lanes[v], shift_v);
    a[v] = load<Vec>(scale_v), b[v] = load<Vec>(shift_v);
  }

  // One block: pixel p's tap (0, 0) input at in[at[p]] (in[p] without kAcrossRows); its P
  // outputs from pixel `first` of each plane, `valid` of them stored.
  auto block = [&](const float* in, const std::ptrdiff_t* at, size_t first, int valid)
      __attribute__((always_inline)) {
    Vec acc[NV][P] = {};
    for (int c = 0; c < channels; ++c) {
      const float* in_c = in + size_t(c) * plane;
      const float* w_c = group + size_t(c) * taps * kFilterBlock;
      auto tap = [&](const float* w_t, const float* in_t) __attribute__((always_inline)) {
        Vec w[NV];
        for (int v = 0; v < NV; ++v)
          w[v] = load<Vec>(w_t + (v / per_block) * block_stride + (v % per_block) * L);
        for (int p = 0; p < P; ++p) {
          const float value = kAcrossRows ? in_t[at[p]] : in_t[p];
          for (int v = 0; v < NV; ++v) acc[v][p] += w[v] * value;
        }
      };
      if constexpr (L == 8 && NV * P > 8) {
        // With 12 accumulators in AVX2's 16 registers, the taps stay a loop: unrolled, GCC
        // keeps a kernel row's 8 inputs in registers and spills accumulators instead (28 stack
        // moves per 36 multiply-adds).
#pragma GCC unroll 1
        for (int t = 0; t < taps; ++t) tap(w_c + t * kFilterBlock, in_c + tap_offset[t]);
      } else {  // unrolled: a kernel row's taps share their inputs' loads
        for (int i = 0; i < K; ++i)
          for (int j = 0; j < K; ++j) tap(w_c + (i * K + j) * kFilterBlock, in_c + i * pw + j);
      }
    }
    // Channel-major out: each vector's lanes go to L planes.
    for (int v = 0; v < NV; ++v) {
      if (lanes[v] == 0) continue;
      float* dst = out + size_t(f0 + v * L) * pixels + first;
      for (int p = 0; p < P; ++p) {
        acc[v][p] = acc[v][p] * a[v] + b[v];
        if (act == Activation::kLeaky) acc[v][p] = acc[v][p] > 0 ? acc[v][p] : .1f * acc[v][p];
      }
      int p = 0;
      constexpr int T = L / 2;  // pixels per transposed tile
      if constexpr (T == 8 || T == 4)
        if (lanes[v] == L)
          for (; p + T <= valid; p += T) store_transposed<Vec, L, T>(acc[v] + p, dst + p, pixels);
      for (; p < valid; ++p) {
        float values[L];
        std::memcpy(values, &acc[v][p], sizeof values);
        for (int l = 0; l < lanes[v]; ++l) dst[size_t(l) * pixels + p] = values[l];
      }
    }
  };

  if constexpr (kAcrossRows) {
    for (int q0 = begin; q0 < end; q0 += P) {
      const int y0 = q0 / ow, x0 = q0 % ow;
      std::ptrdiff_t at[P];
      for (int p = 0; p < P; ++p) {
        const int q = std::min(q0 + p, end - 1);
        at[p] = std::ptrdiff_t(q / ow - y0) * pw + (q % ow - x0);
      }
      block(padded + size_t(y0) * pw + x0, at, size_t(q0), std::min(P, end - q0));
    }
  } else {
    for (int y = 0; y < oh; ++y)
      for (int x0 = begin; x0 < end; x0 += P)
        block(padded + size_t(y) * pw + x0, nullptr, size_t(y) * ow + x0, std::min(P, end - x0));
  }
}

// Where a run of `all` pixels splits into blocks of `big` pixels, then of 4, then of 2 (the
// last possibly partial): the blocks of `big` stop where the rest is a multiple of 4.
struct PixelSplit {
  int bigs_end, fours_end;
};
inline PixelSplit split_pixels(int all, int big) {
  int bigs = all / big * big;
  while (bigs > 0 && (all - bigs) % 4 != 0) bigs -= big;
  if ((all - bigs) % 4 != 0) bigs = all / big * big;
  return {bigs, bigs + (all - bigs) / 4 * 4};
}

// One group of NV x L filters (from block b) over `all` pixels in blocks of P, then of 4, then
// of 2: AVX2's register blocks.
template <int NV, int P, int K, bool kAcross>
__attribute__((always_inline)) inline void conv_filter_group_split(
    const float* padded, int channels, int ph, int pw, const float* packed, const float* scale,
    const float* shift, Activation act, float* out, int oh, int ow, int filters, int b, int all) {
  const PixelSplit split = split_pixels(all, P);
  if (split.bigs_end > 0)
    conv_filter_group<8, NV, P, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                            out, oh, ow, filters, b, 0, split.bigs_end);
  if (split.fours_end > split.bigs_end)
    conv_filter_group<8, NV, 4, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                            out, oh, ow, filters, b, split.bigs_end,
                                            split.fours_end);
  if (all > split.fours_end)
    conv_filter_group<8, NV, 2, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                            out, oh, ow, filters, b, split.fours_end, all);
}

// AVX-512's groups: pairs of blocks of 16 filters x 8 pixels (16 of its 32 registers accumulate),
// a last lone block x 16 pixels; pixels 0 .. all - 1 of each row, or of the map (kAcross).
template <int K, bool kAcross>
__attribute__((always_inline)) inline void conv_filter_blocks_16(
    const float* padded, int channels, int ph, int pw, const float* packed, const float* scale,
    const float* shift, Activation act, float* out, int oh, int ow, int filters, int all) {
  const int blocks = (filters + kFilterBlock - 1) / kFilterBlock;
  int b = 0;
  for (; b + 2 <= blocks; b += 2)
    conv_filter_group<16, 2, 8, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                            out, oh, ow, filters, b, 0, all);
  for (; b < blocks; ++b)
    conv_filter_group<16, 1, 16, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                             out, oh, ow, filters, b, 0, all);
}

// Every filter, in blocks of 16 (the last may be partial: its missing filters are zero weights,
// not stored), in the groups the target's registers hold: pairs of blocks in 16-float vectors x 8
// pixels (AVX-512: 16 of its 32 registers accumulate), or one block of 2 x 8 floats x 6 pixels
// (AVX2: 12 of 16), or 4 x 4 floats x 2 pixels of a row (NEON, SSE2: 8 of 16).
template <int K, int MaxB>
__attribute__((always_inline)) inline void conv_filter_blocks(
    const float* padded, int channels, int ph, int pw, const float* packed, const float* scale,
    const float* shift, Activation act, float* out, int oh, int ow, int filters) {
  const int blocks = (filters + kFilterBlock - 1) / kFilterBlock, rest = filters % kFilterBlock;
  int b = 0;
  if constexpr (MaxB >= 16) {
    // Rows that blocks of 8 do not divide (9 wide: 288x384's last layers) run together, in
    // blocks that span rows: row by row, a 9-pixel row took two blocks, 16 pixels' work.
    if (K != 1 && ow % 8 != 0)
      conv_filter_blocks_16<K, true>(padded, channels, ph, pw, packed, scale, shift, act, out, oh,
                                     ow, filters, oh * ow);
    else
      conv_filter_blocks_16<K, false>(padded, channels, ph, pw, packed, scale, shift, act, out, oh,
                                      ow, filters, ow);
  } else if constexpr (MaxB == 8) {
    // Blocks of 6 pixels, then of 4, then of 2: a 16 x 6 block keeps 12 accumulators for the FMA
    // units' 8 in flight, where 16 x 4 had exactly 8 (xYOLO's 3x3 layers of 32-128 filters on 8x8
    // and 16x16 maps took 6-16% less time: 0.80-0.99 of oneDNN's speed, against 0.71-0.90;
    // docs/benchmarks.md). A 3x3 layer's rows run together (an 8x8 map: 10 x 6 + 4); a 1x1
    // layer's map is one row already (conv2d_stride1_fused), read in a row: through offsets its
    // blocks were no faster than 16 x 4.
    constexpr bool kAcross = K != 1;
    const int all = kAcross ? oh * ow : ow;
    // A last block of 8 filters or fewer runs with the whole block before it, as 3 vectors x 4
    // pixels (a head's 21 filters: 24 lanes, the input read once, as oneDNN pads them).
    const bool half_last = rest > 0 && rest <= 8 && blocks >= 2;
    for (; b < blocks - (half_last ? 2 : 0); ++b)
      conv_filter_group_split<2, 6, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                                out, oh, ow, filters, b, all);
    if (half_last)
      conv_filter_group_split<3, 4, K, kAcross>(padded, channels, ph, pw, packed, scale, shift, act,
                                                out, oh, ow, filters, b, all);
  } else {
    for (; b < blocks; ++b)
      conv_filter_group<4, 4, 2, K, false>(padded, channels, ph, pw, packed, scale, shift, act, out,
                                           oh, ow, filters, b, 0, ow);
  }
}

#define XYOLO_CONV_PIXELS(NAME, TARGET, MAXB, REST)                                             \
  TARGET void NAME(const float* padded, int channels, int ph, int pw, const float* w, int size, \
                   const float* scale, const float* shift, Activation act, float* out, int oh,  \
                   int ow, int filters) {                                                       \
    if (size == 3)                                                                              \
      conv_all<3, MAXB, REST>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,      \
                              filters);                                                         \
    else                                                                                        \
      conv_all<1, MAXB, REST>(padded, channels, ph, pw, w, scale, shift, act, out, oh, ow,      \
                              filters);                                                         \
  }
#define XYOLO_CONV_VARIANT(NAME, TARGET, MAXB)                                                     \
  XYOLO_CONV_PIXELS(NAME, TARGET, MAXB, false)                                                     \
  XYOLO_CONV_PIXELS(NAME##_rest, TARGET, MAXB, true)                                               \
  TARGET void NAME##_blocks(const float* padded, int channels, int ph, int pw,                     \
                            const float* packed, int size, const float* scale, const float* shift, \
                            Activation act, float* out, int oh, int ow, int filters) {             \
    if (size == 3)                                                                                 \
      conv_filter_blocks<3, MAXB>(padded, channels, ph, pw, packed, scale, shift, act, out, oh,    \
                                  ow, filters);                                                    \
    else                                                                                           \
      conv_filter_blocks<1, MAXB>(padded, channels, ph, pw, packed, scale, shift, act, out, oh,    \
                                  ow, filters);                                                    \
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
  Variant conv;         // pixel-vectorised, any filter count: the rows' whole steps
  Variant conv_rest;    // and the columns they leave
  Variant conv_blocks;  // filter-vectorised, blocks of 16 filters (the last may be partial)
  // Where the filter-vectorised path is the faster one, measured against oneDNN per layer
  // (bench_onednn, docs/benchmarks.md): maps up to this wide, and 1x1 layers of any width (their
  // map taken as one row). On AVX-512 the pixel path won on xYOLO's 32x32 map (the filter path
  // took 4x as long) and on its 1x1 layers (0.78-1.05 of oneDNN by filters, 0.86-1.34 by
  // pixels); on AVX2 the filter path took the 32x32 layer from 0.57 to 0.86-0.97 of oneDNN and
  // the 1x1 layers from 0.48-0.71 to 0.61-0.97. At 288x384 and 384x288 the filter path took
  // AVX-512's 18- and 24-wide layers from 0.49 and 0.60 to 0.82-0.86 (its 36-wide one stays on
  // pixels: 0.68 against 0.62), and AVX2's 36-wide one from 0.62 to 0.98.
  int filter_path_widest = 16;
  bool filter_path_1x1 = false;
};

Choice choose() {
  const char* forced = std::getenv("XYOLO_KERNEL");
  const std::string want = forced ? forced : "";
#if defined(__x86_64__)
  __builtin_cpu_init();
  if ((want.empty() || want == "avx512") && __builtin_cpu_supports("avx512f"))
    return {"avx512", conv_avx512, conv_avx512_rest, conv_avx512_blocks, 24};
  if ((want.empty() || want == "avx2" || want == "avx512") && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma"))
    return {"avx2", conv_avx2, conv_avx2_rest, conv_avx2_blocks, 36, true};
#endif
#if defined(__aarch64__)
  if (want.empty() || want == "neon")
    return {"neon", conv_default, conv_default_rest,
            conv_default_blocks};  // NEON is baseline on AArch64
#elif defined(__arm__)
  if ((want.empty() || want == "neon") && (getauxval(AT_HWCAP) & HWCAP_NEON))
    return {"neon", conv_neon, conv_neon_rest, conv_neon_blocks};
#endif
  return {"reference", nullptr, nullptr, nullptr};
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

float* pad_planes(const float* in, Shape s, int padding, int pw, std::vector<float>& padded) {
  const int ph = s.h + 2 * padding;
  constexpr size_t kAlign = 64 / sizeof(float);  // a cache line
  padded.resize(size_t(s.c) * ph * pw + kAlign);
  const size_t skip =
      (kAlign - reinterpret_cast<uintptr_t>(padded.data()) / sizeof(float) % kAlign) % kAlign;
  float* const start = padded.data() + skip;
  for (int c = 0; c < s.c; ++c) {
    float* plane = start + size_t(c) * ph * pw;
    std::fill(plane, plane + size_t(padding) * pw, 0.f);
    std::fill(plane + size_t(padding + s.h) * pw, plane + size_t(ph) * pw, 0.f);
    for (int y = 0; y < s.h; ++y) {
      float* row = plane + size_t(y + padding) * pw;
      std::fill(row, row + padding, 0.f);
      std::memcpy(row + padding, in + (size_t(c) * s.h + y) * s.w, sizeof(float) * s.w);
      std::fill(row + padding + s.w, row + pw, 0.f);
    }
  }
  return start;
}

void pack_filter_major(const float* weights, int filters, int channels, int size,
                       std::vector<float>& packed) {
  const int blocks = (filters + kFilterBlock - 1) / kFilterBlock, taps = size * size;
  packed.resize(size_t(blocks) * channels * taps * kFilterBlock);
  for (int b = 0; b < blocks; ++b)
    for (int c = 0; c < channels; ++c)
      for (int t = 0; t < taps; ++t)
        for (int l = 0, f = b * kFilterBlock; l < kFilterBlock; ++l, ++f)
          packed[((size_t(b) * channels + c) * taps + t) * kFilterBlock + l] =
              f < filters ? weights[(size_t(f) * channels + c) * taps + t] : 0.f;
}

void conv2d_stride1_fused(const float* in, Shape s, const float* weights, int filters, int size,
                          int padding, const float* scale, const float* shift, Activation act,
                          float* out, Shape o, std::vector<float>& padded,
                          const float* filter_major) {
  // A 1x1 convolution without padding does not see rows: the map is taken as one row, so that
  // an 8x8 map fills 16-float vectors and is not padded to 64 columns per row.
  if (size == 1 && padding == 0 && s.h > 1) {
    s = {s.c, 1, s.h * s.w}, o = {o.c, 1, o.h * o.w};
  }
  // Vectorised over filters where the pixel-vectorised path leaves lanes idle (Choice says where).
  const Choice& choice = chosen();
  const bool by_filters =
      filter_major && (o.w <= choice.filter_path_widest || (size == 1 && choice.filter_path_1x1));
  // Zero-padded input, wide enough that the last register block reads inside the buffer: the
  // pixel-vectorised path reads blocks of up to 64 pixels, the filter-vectorised one of up to 16.
  const int widest = by_filters ? kFilterRow : 4 * kBlock;
  // The pixel path's shifted rows read a vector past their last block (conv_rows).
  const int tail = by_filters ? size - 1 : std::max(size - 1, kBlock);
  const int ph = s.h + 2 * padding, pw = (o.w + widest - 1) / widest * widest + tail;
  // Without padding, rows as wide as the blocks read the input where it is (a 1x1 layer's whole
  // map, a multiple of 16: 8x8, 16x16); the copy cost a head's 1x1 layer a tenth of its time.
  const float* planes = padding == 0 && pw == s.w ? in : pad_planes(in, s, padding, pw, padded);
  if (by_filters) {
    choice.conv_blocks(planes, s.c, ph, pw, filter_major, size, scale, shift, act, out, o.h, o.w,
                       filters);
    return;
  }
  choice.conv(planes, s.c, ph, pw, weights, size, scale, shift, act, out, o.h, o.w, filters);
  choice.conv_rest(planes, s.c, ph, pw, weights, size, scale, shift, act, out, o.h, o.w, filters);
}

}  // namespace xyolo::infer::kernels
