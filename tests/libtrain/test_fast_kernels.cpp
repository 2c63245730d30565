// The engine's fast kernels against the reference pairs (themselves checked against finite
// differences in test_gradients.cpp), on both convolution paths and odd shapes.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "infer_support.h"

#include "xyolo/infer/cfg.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/fast_kernels.h"
#include "xyolo/train/init.h"
#include "xyolo/train/kernels.h"
#include "xyolo/train/xyolo_cfg.h"

using namespace xyolo::train;
using xyolo::infer::Activation;

using xyolo::testing::random_vector;

namespace {

void expect_close(const std::vector<float>& fast, const std::vector<float>& reference,
                  double tolerance, const std::string& what) {
  ASSERT_EQ(fast.size(), reference.size()) << what;
  double scale = 0;
  for (float r : reference) scale = std::max(scale, double(std::fabs(r)));
  for (size_t i = 0; i < fast.size(); ++i)
    ASSERT_NEAR(fast[i], reference[i], tolerance * (1 + scale)) << what << " at " << i;
}

struct Case {
  int batch, channels, height, width, filters, size, stride, padding;
};

}  // namespace

std::string path_name(ConvPath path) {
  return path == ConvPath::kDirect ? " direct" : path == ConvPath::kOnednn ? " oneDNN" : " gemm";
}

TEST(FastKernels, ConvolutionForwardAndBackwardOnEveryPath) {
  std::mt19937 rng(5);
  for (bool onednn : {true, false}) {
    use_onednn_convolutions(onednn);
    for (const Case& c : {Case{3, 3, 37, 29, 2, 3, 1, 1},   // direct: the first layer's shape
                          Case{2, 2, 16, 70, 4, 3, 1, 1},   // direct, wider than a register block
                          Case{2, 3, 6, 256, 2, 3, 1, 1},   // direct, the first layer's width
                          Case{2, 4, 5, 64, 8, 3, 1, 1},    // direct, vector weight gradient
                          Case{2, 4, 9, 9, 8, 1, 1, 0},     // direct, 1x1
                          Case{3, 8, 11, 13, 16, 3, 1, 1},  // GEMM
                          Case{2, 16, 8, 8, 5, 1, 1, 0},    // GEMM, 1x1
                          Case{2, 5, 12, 10, 6, 3, 2, 1},   // GEMM, stride 2
                          Case{2, 8, 11, 13, 4, 3, 2, 1}})  // stride 2, odd: asymmetric padding
    {
      ConvShape s;
      s.batch = c.batch, s.in = {c.channels, c.height, c.width};
      s.size = c.size, s.stride = c.stride, s.padding = c.padding;
      s.out = {c.filters, (c.height + 2 * c.padding - c.size) / c.stride + 1,
               (c.width + 2 * c.padding - c.size) / c.stride + 1};
      const std::string what =
          std::to_string(c.channels) + "->" + std::to_string(c.filters) + path_name(conv_path(s));
      const std::vector<float> in = random_vector(size_t(s.batch) * s.in.size(), rng),
                               w = random_vector(size_t(c.filters) * s.patch(), rng),
                               d_out = random_vector(size_t(s.batch) * s.out.size(), rng);
      std::vector<float> out_ref(d_out.size()), out_fast(d_out.size()), columns;
      Workspace ws;
      conv2d_forward(out_ref.data(), in.data(), w.data(), s, columns);
      std::vector<double> moments = {1.0};
      conv2d_forward_fast(out_fast.data(), in.data(), w.data(), s, ws, &moments);
      expect_close(out_fast, out_ref, 1e-5, what + " forward");
      // The moments taken on the way: batch_moments' on the direct path, none on the others.
      if (conv_path(s) == ConvPath::kDirect) {
        const std::vector<double> expected =
            batch_moments(out_fast.data(), s.batch, s.out.c, s.out.h * s.out.w);
        ASSERT_EQ(moments.size(), expected.size()) << what;
        for (size_t k = 0; k < expected.size(); ++k)
          EXPECT_NEAR(moments[k], expected[k], 1e-9 * (1 + std::fabs(expected[k]))) << what;
      } else {
        EXPECT_TRUE(moments.empty()) << what;
      }

      // Accumulating: both start from the same non-zero gradients.
      std::vector<float> d_in_ref = random_vector(in.size(), rng), d_in_fast = d_in_ref;
      std::vector<float> d_w_ref = random_vector(w.size(), rng), d_w_fast = d_w_ref;
      conv2d_backward(d_in_ref.data(), d_w_ref.data(), d_out.data(), in.data(), w.data(), s,
                      columns);
      conv2d_backward_fast(d_in_fast.data(), d_w_fast.data(), d_out.data(), in.data(), w.data(), s,
                           ws);
      expect_close(d_in_fast, d_in_ref, 1e-5, what + " input gradient");
      expect_close(d_w_fast, d_w_ref, 1e-5, what + " weight gradient");
      // Without an input gradient (the image).
      std::vector<float> d_w_only = random_vector(w.size(), rng), d_w_only_ref = d_w_only;
      conv2d_backward(nullptr, d_w_only_ref.data(), d_out.data(), in.data(), w.data(), s, columns);
      conv2d_backward_fast(nullptr, d_w_only.data(), d_out.data(), in.data(), w.data(), s, ws);
      expect_close(d_w_only, d_w_only_ref, 1e-5, what + " weights only");
    }
  }
  ConvShape first;
  first.in = {3, 256, 256}, first.out = {2, 256, 256};
  EXPECT_EQ(conv_path(first), ConvPath::kDirect);
  first.in.c = 64;
  EXPECT_EQ(conv_path(first), ConvPath::kGemm);
  use_onednn_convolutions(true);
  EXPECT_EQ(conv_path(first), ConvPath::kOnednn);
}

TEST(FastKernels, BatchNormFusedWithTheActivation) {
  std::mt19937 rng(6);
  const int batch = 3, channels = 4, spatial = 50;
  for (Activation a : {Activation::kLeaky, Activation::kLinear, Activation::kLogistic}) {
    const std::vector<float> x = random_vector(size_t(batch) * channels * spatial, rng, -2, 3),
                             scale = random_vector(channels, rng, .5f, 1.5f),
                             bias = random_vector(channels, rng),
                             d_out = random_vector(x.size(), rng);
    std::vector<float> out_ref(x.size()), normalized(x.size()), mean_ref(channels),
        var_ref(channels), rm_ref(channels, .1f), rv_ref(channels, .2f);
    batchnorm_forward_train(out_ref.data(), normalized.data(), mean_ref.data(), var_ref.data(),
                            x.data(), scale.data(), bias.data(), rm_ref.data(), rv_ref.data(),
                            batch, channels, spatial);
    activation_forward(out_ref.data(), out_ref.size(), a);
    std::vector<float> out(x.size()), mean(channels), var(channels), rm(channels, .1f),
        rv(channels, .2f);
    batchnorm_activation_forward(out.data(), mean.data(), var.data(), x.data(), scale.data(),
                                 bias.data(), rm.data(), rv.data(), batch, channels, spatial, a);
    expect_close(out, out_ref, 1e-5, "forward");
    expect_close(mean, mean_ref, 1e-6, "mean");
    expect_close(var, var_ref, 1e-5, "variance");
    expect_close(rm, rm_ref, 1e-6, "rolling mean");
    expect_close(rv, rv_ref, 1e-6, "rolling variance");

    std::vector<float> pre(x.size(), 0.f), d_x_ref(x.size(), 0.f);
    std::vector<float> d_scale_ref(channels, .3f), d_bias_ref(channels, -.2f);
    activation_backward(pre.data(), d_out.data(), out_ref.data(), x.size(), a);
    batchnorm_backward(d_x_ref.data(), d_scale_ref.data(), d_bias_ref.data(), pre.data(), x.data(),
                       normalized.data(), mean_ref.data(), var_ref.data(), scale.data(), batch,
                       channels, spatial);
    std::vector<float> d_x(x.size(), 123.f), d_scale(channels, .3f), d_bias(channels, -.2f);
    batchnorm_activation_backward(d_x.data(), d_scale.data(), d_bias.data(), d_out.data(),
                                  out.data(), x.data(), mean.data(), var.data(), scale.data(),
                                  bias.data(), batch, channels, spatial, a);
    expect_close(d_x, d_x_ref, 1e-5, "d_x (overwritten)");
    expect_close(d_scale, d_scale_ref, 1e-5, "d_scale (accumulated)");
    expect_close(d_bias, d_bias_ref, 1e-5, "d_bias (accumulated)");
  }
}

TEST(FastKernels, MaxPoolForward) {
  std::mt19937 rng(8);
  for (auto [size, stride, padding, h] : {std::tuple{2, 2, 1, 10}, std::tuple{2, 2, 1, 9},
                                          std::tuple{2, 1, 1, 7}, std::tuple{3, 2, 2, 8}}) {
    const xyolo::infer::Shape in{3, h, h + 1};
    const xyolo::infer::Shape out{3, (h + padding - size) / stride + 1,
                                  (h + 1 + padding - size) / stride + 1};
    std::vector<float> x = random_vector(size_t(2) * in.size(), rng);
    x[5] = x[6];  // a tie: the first wins in both
    std::vector<float> y_ref(size_t(2) * out.size()), y(y_ref.size());
    std::vector<int32_t> a_ref(y.size()), a(y.size());
    maxpool_forward(y_ref.data(), a_ref.data(), x.data(), 2, in, out, size, stride, padding);
    maxpool_forward_fast(y.data(), a.data(), x.data(), 2, in, out, size, stride, padding);
    EXPECT_EQ(y, y_ref) << size << " " << stride << " " << h;
    EXPECT_EQ(a, a_ref) << size << " " << stride << " " << h;
  }
}

// Batch-norm, leaky and a 2x2 stride-2 pool in one pass give what the three give one after the
// other, to the bit (the same float operations), ties and an odd height included.
TEST(FastKernels, BatchNormLeakyMaxPoolInOnePass) {
  std::mt19937 rng(13);
  const int batch = 3;
  const xyolo::infer::Shape in{4, 11, 12}, out{4, 5, 6};
  ASSERT_TRUE(maxpool_is_2x2_stride_2(in, out, 2, 2, 0));
  EXPECT_FALSE(maxpool_is_2x2_stride_2(in, {4, 11, 12}, 2, 1, 1));
  std::vector<float> x = random_vector(size_t(batch) * in.size(), rng, -2, 3);
  x[1] = x[0], x[12] = x[0];  // ties in the first window
  const std::vector<float> scale = random_vector(in.c, rng, -1.5f, 1.5f),  // negative: min wins
      bias = random_vector(in.c, rng);
  std::vector<float> y(x.size()), mean(in.c), var(in.c), pooled_ref(size_t(batch) * out.size());
  std::vector<int32_t> argmax_ref(pooled_ref.size());
  batchnorm_activation_forward(y.data(), mean.data(), var.data(), x.data(), scale.data(),
                               bias.data(), nullptr, nullptr, batch, in.c, in.h * in.w,
                               Activation::kLeaky);
  maxpool_forward_fast(pooled_ref.data(), argmax_ref.data(), y.data(), batch, in, out, 2, 2, 0);

  std::vector<float> mean2(in.c), var2(in.c), pooled(pooled_ref.size()), winner(pooled.size());
  std::vector<int32_t> argmax(pooled.size());
  const std::vector<double> sums = batch_moments(x.data(), batch, in.c, in.h * in.w);
  batchnorm_statistics(sums.data(), double(batch) * in.h * in.w, in.c, mean2.data(), var2.data(),
                       nullptr, nullptr);
  EXPECT_EQ(mean2, mean);
  EXPECT_EQ(var2, var);
  batchnorm_leaky_maxpool(pooled.data(), argmax.data(), winner.data(), x.data(), mean.data(),
                          var.data(), scale.data(), bias.data(), batch, in, out);
  EXPECT_EQ(pooled, pooled_ref);
  EXPECT_EQ(argmax, argmax_ref);
  for (size_t k = 0; k < winner.size(); ++k) ASSERT_EQ(winner[k], x[size_t(argmax[k])]) << k;

  // The backward from the pool's gradient: what the pool's backward, then the dense batch-norm
  // gradient give.
  const std::vector<float> d_pooled = random_vector(pooled.size(), rng);
  std::vector<float> d_y(x.size(), 0.f);
  maxpool_backward_batched(d_y.data(), d_pooled.data(), argmax.data(), batch, out.size());
  std::vector<float> d_scale_ref(in.c, .3f), d_bias_ref(in.c, -.2f), d_scale(in.c, .3f),
      d_bias(in.c, -.2f);
  const BatchnormGradient dense(d_scale_ref.data(), d_bias_ref.data(), d_y.data(), y.data(),
                                x.data(), mean.data(), var.data(), scale.data(), bias.data(), batch,
                                in.c, in.h * in.w, Activation::kLeaky);
  const BatchnormGradient from_pool(
      d_scale.data(), d_bias.data(),
      PooledGradient{d_pooled.data(), argmax.data(), winner.data(), out.h * out.w}, x.data(),
      mean.data(), var.data(), scale.data(), bias.data(), batch, in.c, in.h * in.w);
  expect_close(d_scale, d_scale_ref, 1e-6, "scale gradient");
  expect_close(d_bias, d_bias_ref, 1e-6, "bias gradient");
  std::vector<float> d_x_ref(x.size()), d_x(x.size(), 123.f);
  dense.all(d_x_ref.data(), batch);
  from_pool.all(d_x.data(), batch);
  expect_close(d_x, d_x_ref, 1e-6, "d_x");
}

// Which convolutions the engine runs with the pool after them: xYOLO's 2x2 stride-2 pools, but
// not layer 8's (a route reads layer 8 as well), nor layer 10's stride-1 pool, nor XNOR layers
// or the reference kernels.
TEST(FastKernels, TheEnginePoolsIntoTheNextLayerWhereNothingElseReads) {
  XyoloCfgOptions o;
  o.width = o.height = 96;
  o.xnor = XnorLayers::kNone;
  xyolo::infer::Network net =
      xyolo::infer::Network::from_cfg(xyolo::infer::parse_cfg(xyolo_cfg(o), "t"));
  Engine fast(net, 2), reference(net, 2, Kernels::kReference);
  for (size_t i = 0; i < net.layers().size(); ++i) {
    EXPECT_EQ(fast.pools_into_next(i), i == 0 || i == 2 || i == 4 || i == 6) << i;
    EXPECT_FALSE(reference.pools_into_next(i)) << i;
    EXPECT_EQ(fast.output(i).empty(), fast.pools_into_next(i)) << i;
  }
}

TEST(FastKernels, MaxPoolBackwardPerImage) {
  std::mt19937 rng(7);
  const int batch = 4;
  const xyolo::infer::Shape in{3, 9, 9}, out{3, 9, 9};  // 2x2 stride 1: overlapping windows
  const std::vector<float> x = random_vector(size_t(batch) * in.size(), rng),
                           d_out = random_vector(size_t(batch) * out.size(), rng);
  std::vector<float> y(d_out.size());
  std::vector<int32_t> argmax(d_out.size());
  maxpool_forward(y.data(), argmax.data(), x.data(), batch, in, out, 2, 1, 1);
  std::vector<float> ref(x.size(), .5f), fast(x.size(), .5f);
  maxpool_backward(ref.data(), d_out.data(), argmax.data(), d_out.size());
  maxpool_backward_batched(fast.data(), d_out.data(), argmax.data(), batch, out.size());
  EXPECT_EQ(fast, ref);
}

// The whole engine, fast against reference (the one golden-tested against libdarknet.so), on the
// float xYOLO at 96x96: the first step's loss and every weight gradient agree to rounding; the loss
// stays close over three steps at a high rate (burn-in 0, rate .01: later steps amplify rounding
// differences in batch-norm's sums, as two Darknet builds would differ). The float variant: in
// XNOR layers a rounding difference near 0 flips an input's sign, which is another network.
TEST(FastKernels, TheEngineAgreesWithTheReference) {
  XyoloCfgOptions o;
  o.width = o.height = 96;
  o.xnor = XnorLayers::kNone;
  std::string text = xyolo_cfg(o);
  text.replace(text.find("burn_in=1000"), 12, "burn_in=0");
  auto make = [&] {
    xyolo::infer::Network net = xyolo::infer::Network::from_cfg(xyolo::infer::parse_cfg(text, "t"));
    initialize_like_darknet(net, 11);
    return net;
  };
  xyolo::infer::Network fast_net = make(), reference_net = make();
  const int batch = 4;
  Engine fast(fast_net, batch), reference(reference_net, batch, Kernels::kReference);
  std::mt19937 rng(12);
  const std::vector<float> images = random_vector(size_t(batch) * 3 * 96 * 96, rng, 0, 1);
  const std::vector<std::vector<TruthBox>> truths(
      batch, {{0, .4f, .5f, .1f, .12f}, {1, .7f, .6f, .05f, .05f}});
  for (int step = 1; step <= 3; ++step) {
    const float a = fast.forward_backward(images.data(), truths);
    const float b = reference.forward_backward(images.data(), truths);
    EXPECT_NEAR(a, b, (step == 1 ? 1e-5 : 1e-3) * b) << "step " << step;
    for (size_t i = 0; step == 1 && i < fast_net.layers().size(); ++i) {
      const auto& x = fast.weight_gradient(i);
      const auto& y = reference.weight_gradient(i);
      double worst = 0, scale = 0;
      for (size_t k = 0; k < x.size(); ++k) {
        worst = std::max(worst, double(std::fabs(x[k] - y[k])));
        scale = std::max(scale, double(std::fabs(y[k])));
      }
      EXPECT_LE(worst, 1e-4 * scale) << "weight gradient of layer " << i;
    }
    fast.update(.01f, batch);
    reference.update(.01f, batch);
  }
}

// The batch-norm backward's second half run per image inside the convolution's backward gives
// what the two run one after the other give, on the direct path (fused) and the others.
TEST(FastKernels, BatchNormGradientFusedIntoTheConvolution) {
  std::mt19937 rng(9);
  for (const Case& c : {Case{3, 3, 10, 32, 4, 3, 1, 1}, Case{2, 8, 6, 6, 4, 3, 1, 1}}) {
    ConvShape s;
    s.batch = c.batch, s.in = {c.channels, c.height, c.width},
    s.out = {c.filters, c.height, c.width};
    const int spatial = c.height * c.width;
    const std::vector<float> in = random_vector(size_t(s.batch) * s.in.size(), rng),
                             w = random_vector(size_t(c.filters) * s.patch(), rng),
                             x = random_vector(size_t(s.batch) * s.out.size(), rng, -2, 3),
                             d_out = random_vector(x.size(), rng),
                             scale = random_vector(c.filters, rng, .5f, 1.5f),
                             bias = random_vector(c.filters, rng);
    std::vector<float> y(x.size()), mean(c.filters), var(c.filters);
    batchnorm_activation_forward(y.data(), mean.data(), var.data(), x.data(), scale.data(),
                                 bias.data(), nullptr, nullptr, s.batch, c.filters, spatial,
                                 Activation::kLeaky);
    std::vector<float> d_scale(c.filters, 0.f), d_bias(c.filters, 0.f), d_x(x.size());
    batchnorm_activation_backward(d_x.data(), d_scale.data(), d_bias.data(), d_out.data(), y.data(),
                                  x.data(), mean.data(), var.data(), scale.data(), bias.data(),
                                  s.batch, c.filters, spatial, Activation::kLeaky);
    Workspace ws;
    std::vector<float> d_in_ref(in.size(), .5f), d_w_ref(w.size(), .25f);
    conv2d_backward_fast(d_in_ref.data(), d_w_ref.data(), d_x.data(), in.data(), w.data(), s, ws);

    std::vector<float> fused_scale(c.filters, 0.f), fused_bias(c.filters, 0.f);
    const BatchnormGradient gradient(fused_scale.data(), fused_bias.data(), d_out.data(), y.data(),
                                     x.data(), mean.data(), var.data(), scale.data(), bias.data(),
                                     s.batch, c.filters, spatial, Activation::kLeaky);
    std::vector<float> d_in(in.size(), .5f), d_w(w.size(), .25f);
    conv2d_backward_fast(d_in.data(), d_w.data(), gradient, in.data(), w.data(), s, ws);
    const std::string what = path_name(conv_path(s));
    expect_close(d_in, d_in_ref, 1e-6, what + " input gradient");
    expect_close(d_w, d_w_ref, 1e-6, what + " weight gradient");
    expect_close(fused_scale, d_scale, 1e-6, what + " scale gradient");
    expect_close(fused_bias, d_bias, 1e-6, what + " bias gradient");
  }
}
