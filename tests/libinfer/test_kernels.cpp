// Fast kernels against the portable reference over random shapes (ncnn's test_convolution habit).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "infer_support.h"
#include "xyolo/infer/kernels.h"

using namespace xyolo::infer;
using xyolo::testing::compare;

namespace {

// Random input, weights, scale and shift for the shape; the fast kernel (through the
// filter-vectorised path with `filter_major`) against the reference convolution fused as the
// fast one fuses it: conv * scale + shift, then the activation.
void expect_fast_matches_reference(Shape in, int filters, int size, int padding, Activation act,
                                   bool filter_major, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  const Shape out{filters, in.h + 2 * padding - size + 1, in.w + 2 * padding - size + 1};
  std::vector<float> x(in.size()), w(size_t(filters) * in.c * size * size), scale(filters),
      shift(filters);
  for (auto* v : {&x, &w, &scale, &shift})
    for (float& e : *v) e = u(rng);
  std::vector<float> reference(out.size()), fast(out.size()), scratch, packed;
  kernels::conv2d(x.data(), in, w.data(), filters, size, 1, padding, reference.data(), out,
                  scratch);
  const size_t plane = size_t(out.h) * out.w;
  for (int f = 0; f < filters; ++f)
    for (size_t p = 0; p < plane; ++p) {
      float& v = reference[f * plane + p];
      v = v * scale[f] + shift[f];
      if (act == Activation::kLeaky && v < 0) v *= .1f;
    }
  if (filter_major) {
    kernels::pack_filter_major(w.data(), filters, in.c, size, packed);
    ASSERT_EQ(packed.size(), size_t(filters + 15) / 16 * 16 * in.c * size * size);
  }
  kernels::conv2d_stride1_fused(x.data(), in, w.data(), filters, size, padding, scale.data(),
                                shift.data(), act, fast.data(), out, scratch,
                                filter_major ? packed.data() : nullptr);
  const auto m = compare(fast.data(), reference.data(), out.size(), 1e-5, 1e-4);
  EXPECT_LE(m.worst, 1.0) << kernels::active_kernel() << " c=" << in.c << " h=" << in.h
                          << " w=" << in.w << " filters=" << filters << " size=" << size
                          << " pad=" << padding << (filter_major ? " filter-major" : "") << ": at "
                          << m.index << " " << m.ours << " vs " << m.reference;
}

}  // namespace

TEST(Kernels, DirectConvMatchesReferenceOnRandomShapes) {
  if (!kernels::fast_kernels())
    GTEST_SKIP() << "no fast kernel on this CPU (" << kernels::active_kernel() << ")";
  std::mt19937 rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    const int size = trial % 2 ? 3 : 1, padding = size == 3 ? int(rng() % 2) : 0;
    const Shape in{1 + int(rng() % 70), size + int(rng() % 37), size + int(rng() % 41)};
    const int filters = 1 + int(rng() % 9);
    const Activation act = trial % 3 ? Activation::kLeaky : Activation::kLinear;
    expect_fast_matches_reference(in, filters, size, padding, act, false, rng);
  }
}

// Every way the pixel-vectorised path splits a row: whole steps of its blocks, fewer blocks for
// the rest, and on AVX-512 a last block of 8 where at most 8 pixels are left (288x384's maps are
// 288, 144, 72, 36, 18 and 9 wide); every filter grouping (8, 4, 2, 1 and what is left).
TEST(Kernels, DirectConvCoversEveryRowTail) {
  if (!kernels::fast_kernels())
    GTEST_SKIP() << "no fast kernel on this CPU (" << kernels::active_kernel() << ")";
  std::mt19937 rng(17);
  for (const int width : {9, 17, 18, 24, 30, 36, 40, 56, 72, 100, 120, 144, 288})
    for (const int size : {1, 3})
      for (const int filters : {1, 2, 3, 4, 7, 8, 12})
        expect_fast_matches_reference({3, 2, width}, filters, size, size == 3 ? 1 : 0,
                                      Activation::kLeaky, false, rng);
}

// The filter-vectorised path (blocks of 16 filters, the last may be partial) on the shapes of
// layers with 16 filters or more: maps down to 1x1 and 8x8, 1x1 and 3x3 kernels, filter counts
// with and without a partial block (21: a head's), odd channel counts.
TEST(Kernels, FilterVectorisedConvMatchesReference) {
  if (!kernels::fast_kernels())
    GTEST_SKIP() << "no fast kernel on this CPU (" << kernels::active_kernel() << ")";
  std::mt19937 rng(11);
  const int filter_counts[] = {16, 21, 32, 48, 64, 128, 37};
  for (int trial = 0; trial < 42; ++trial) {
    const int size = trial % 2 ? 3 : 1, padding = size == 3 ? int(rng() % 2) : 0;
    const int side = trial % 3 == 0 ? 8 : size + int(rng() % 20);
    const Shape in{1 + int(rng() % 130), side, trial % 5 == 0 ? side + 3 : side};
    const Activation act = trial % 3 ? Activation::kLeaky : Activation::kLinear;
    expect_fast_matches_reference(in, filter_counts[trial % 7], size, padding, act, true, rng);
  }
}

// Every way the paths split a map into register blocks: AVX2 runs the map's rows together in
// blocks of 6, then 4, then 2 pixels (8x8: 10 x 6 + 4; 8x13: 16 x 6 + 2 x 4; 3x13: 6 x 6 + 2 + a
// partial 2; 3x1: a whole 2 and a partial one), and a last block of 8 filters or fewer (21 = 16
// + 5) with the block before it, 3 vectors in blocks of 4 pixels, then 2; AVX-512 and NEON take
// whole rows; 3x3 and 1x1 kernels (a 1x1 map is taken as one row); a last block of 5 and of 11
// filters.
TEST(Kernels, FilterVectorisedConvCoversEveryRowSplit) {
  if (!kernels::fast_kernels())
    GTEST_SKIP() << "no fast kernel on this CPU (" << kernels::active_kernel() << ")";
  std::mt19937 rng(13);
  for (const int height : {3, 8})
    for (const int width : {1, 4, 6, 8, 9, 13, 15, 16, 18, 30, 32, 36})
      for (const int size : {1, 3})
        for (const int filters : {32, 21, 27})
          expect_fast_matches_reference({5, height, width}, filters, size, size == 3 ? 1 : 0,
                                        Activation::kLeaky, true, rng);
}

TEST(Kernels, XnorCountsSignAgreementsAndPadsWithZero) {
  // 1 channel, 2x2 input (+,-,-,+), one 3x3 filter of all +: at (0,0) the 4 inside taps give
  // +1 -1 -1 +1 = 0; the 5 padded taps give nothing (AlexeyAB's -1 padding would give -5).
  const std::vector<float> x = {1, -1, -2, 3};
  std::vector<uint64_t> packed(4);
  kernels::pack_signs(x.data(), {1, 2, 2}, 1, packed.data());
  const std::vector<uint64_t> weights(9, 1);
  std::vector<float> out(4);
  kernels::xnor_conv2d(packed.data(), {1, 2, 2}, weights.data(), 1, 3, 1, 1, 1, out.data(),
                       {1, 2, 2});
  EXPECT_EQ(out, (std::vector<float>{0, 0, 0, 0}));
  const std::vector<float> zero = {0, 0, 0, 0};  // x > 0 ? 1 : -1, so 0 is -1
  kernels::pack_signs(zero.data(), {1, 2, 2}, 1, packed.data());
  kernels::xnor_conv2d(packed.data(), {1, 2, 2}, weights.data(), 1, 3, 1, 1, 1, out.data(),
                       {1, 2, 2});
  EXPECT_EQ(out, (std::vector<float>{-4, -4, -4, -4}));
}

TEST(Kernels, LogisticInPlaceIsStdExpsLogistic) {
  std::vector<float> x;
  for (float v = -120; v <= 120; v += .01f) x.push_back(v);
  for (float v : {0.f, -0.f, 1e-30f, -1e-30f, 86.9f, -86.9f, 87.1f, -87.1f, 1e30f, -1e30f})
    x.push_back(v);
  std::vector<float> y = x;
  kernels::logistic_in_place(y.data(), y.size());  // odd length: the vector loop's tail as well
  ASSERT_EQ(y.size() % 2, 1u);
  for (size_t i = 0; i < x.size(); ++i) {
    const double expected = 1 / (1 + std::exp(-double(x[i])));
    ASSERT_NEAR(y[i], expected, std::max(1e-6 * expected, 1e-37)) << "logistic(" << x[i] << ")";
  }
}
