// Every training kernel's backward against central finite differences of its forward, for the
// loss L = sum_i r_i * out_i with fixed random r (so d_out = r).
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "infer_support.h"

#include "xyolo/train/kernels.h"

using namespace xyolo::train;
using xyolo::infer::Activation;

using xyolo::testing::random_vector;

namespace {

double dot(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += double(a[i]) * b[i];
  return s;
}

// Compares analytic[i] with (L(x + eps e_i) - L(x - eps e_i)) / 2 eps at every index of x.
void expect_gradient(const char* what, std::vector<float>& x, const std::vector<float>& analytic,
                     const std::function<double()>& loss, float eps = 1e-2f,
                     double tolerance = 2e-3) {
  ASSERT_EQ(x.size(), analytic.size()) << what;
  for (size_t i = 0; i < x.size(); ++i) {
    const float keep = x[i];
    x[i] = keep + eps;
    const double up = loss();
    x[i] = keep - eps;
    const double down = loss();
    x[i] = keep;
    const double numeric = (up - down) / (2 * eps);
    EXPECT_NEAR(analytic[i], numeric, tolerance + tolerance * std::fabs(numeric))
        << what << " at " << i;
  }
}

}  // namespace

TEST(Gradients, Convolution) {
  std::mt19937 rng(1);
  for (auto [size, stride, padding] :
       {std::tuple{3, 1, 1}, std::tuple{3, 2, 0}, std::tuple{1, 1, 0}}) {
    ConvShape s;
    s.batch = 2, s.in = {3, 7, 6}, s.size = size, s.stride = stride, s.padding = padding;
    s.out = {4, (7 + 2 * padding - size) / stride + 1, (6 + 2 * padding - size) / stride + 1};
    std::vector<float> in = random_vector(s.batch * s.in.size(), rng),
                       w = random_vector(4 * s.patch(), rng);
    const std::vector<float> r = random_vector(s.batch * s.out.size(), rng);
    std::vector<float> out(r.size()), columns;
    auto loss = [&] {
      conv2d_forward(out.data(), in.data(), w.data(), s, columns);
      return dot(out, r);
    };
    std::vector<float> d_in(in.size(), 0.f), d_w(w.size(), 0.f);
    conv2d_backward(d_in.data(), d_w.data(), r.data(), in.data(), w.data(), s, columns);
    expect_gradient("conv d_in", in, d_in, loss);
    expect_gradient("conv d_weights", w, d_w, loss);
  }
}

// Darknet's batch-norm backward treats the variance as biased (1/m) although its forward divides by
// m - 1, and uses sqrt(var + 1e-5) where the forward has sqrt(var) + 1e-6: its gradient is off by
// O(1/m). With m = 3 x 200 the check holds at 0.5%.
TEST(Gradients, BatchNormTrainingMode) {
  std::mt19937 rng(2);
  const int batch = 3, channels = 2, spatial = 200;
  std::vector<float> x = random_vector(batch * channels * spatial, rng, -2, 2);
  std::vector<float> scale = random_vector(channels, rng, .5f, 1.5f),
                     bias = random_vector(channels, rng);
  const std::vector<float> r = random_vector(x.size(), rng);
  std::vector<float> out(x.size()), normalized(x.size()), mean(channels), variance(channels);
  auto loss = [&] {
    batchnorm_forward_train(out.data(), normalized.data(), mean.data(), variance.data(), x.data(),
                            scale.data(), bias.data(), nullptr, nullptr, batch, channels, spatial);
    return dot(out, r);
  };
  loss();
  std::vector<float> d_x(x.size(), 0.f), d_scale(channels, 0.f), d_bias(channels, 0.f);
  batchnorm_backward(d_x.data(), d_scale.data(), d_bias.data(), r.data(), x.data(),
                     normalized.data(), mean.data(), variance.data(), scale.data(), batch, channels,
                     spatial);
  expect_gradient("bn d_x", x, d_x, loss, 1e-2f, 5e-3);  // loss sums 1,200 terms: float noise ~1e-4
  expect_gradient("bn d_scale", scale, d_scale, loss);
  expect_gradient("bn d_bias", bias, d_bias, loss);
}

TEST(Gradients, BatchNormRollingStatisticsAsDarknet) {
  const std::vector<float> x = {1, 2, 3,
                                4};  // one channel, 4 values: mean 2.5, unbiased variance 5/3
  std::vector<float> out(4), normalized(4), mean(1), variance(1), rolling_mean = {0},
                                                                  rolling_variance = {1};
  const float scale = 1, bias = 0;
  batchnorm_forward_train(out.data(), normalized.data(), mean.data(), variance.data(), x.data(),
                          &scale, &bias, rolling_mean.data(), rolling_variance.data(), 1, 1, 4);
  EXPECT_FLOAT_EQ(mean[0], 2.5f);
  EXPECT_FLOAT_EQ(variance[0], 5.f / 3);
  EXPECT_FLOAT_EQ(rolling_mean[0], .01f * 2.5f);
  EXPECT_FLOAT_EQ(rolling_variance[0], .99f + .01f * 5.f / 3);
  EXPECT_FLOAT_EQ(normalized[3], 1.5f / (std::sqrt(5.f / 3) + .000001f));
}

TEST(Gradients, BiasAndActivations) {
  std::mt19937 rng(3);
  std::vector<float> bias = random_vector(3, rng), base = random_vector(2 * 3 * 5, rng);
  const std::vector<float> r = random_vector(base.size(), rng);
  auto bias_loss = [&] {
    std::vector<float> out = base;
    bias_forward(out.data(), bias.data(), 2, 3, 5);
    return dot(out, r);
  };
  std::vector<float> d_bias(3, 0.f);
  bias_backward(d_bias.data(), r.data(), 2, 3, 5);
  expect_gradient("bias", bias, d_bias, bias_loss);
  const std::vector<float> r40 = random_vector(40, rng);
  for (Activation a : {Activation::kLeaky, Activation::kLogistic, Activation::kLinear}) {
    std::vector<float> x = random_vector(40, rng, -3, 3);
    for (float& v : x)
      if (std::fabs(v) < .05f) v = .5f;  // away from leaky's kink
    auto loss = [&] {
      std::vector<float> y = x;
      activation_forward(y.data(), y.size(), a);
      return dot(y, r40);
    };
    std::vector<float> y = x;
    activation_forward(y.data(), y.size(), a);
    std::vector<float> d_x(x.size(), 0.f);
    activation_backward(d_x.data(), r40.data(), y.data(), x.size(), a);
    expect_gradient("activation", x, d_x, loss, 1e-3f);
  }
}

TEST(Gradients, MaxPoolUpsampleRoute) {
  std::mt19937 rng(4);
  for (auto [size, stride, padding] :
       {std::tuple{2, 2, 1}, std::tuple{2, 1, 1}, std::tuple{3, 2, 2}}) {
    const Shape s{2, 6, 5};
    const Shape o{2, (6 + padding - size) / stride + 1, (5 + padding - size) / stride + 1};
    std::vector<float> in(2 * s.size());
    for (size_t i = 0; i < in.size(); ++i)
      in[i] = float((i * 37) % in.size()) / in.size();  // distinct: no ties
    const std::vector<float> r = random_vector(2 * o.size(), rng);
    std::vector<float> out(r.size());
    std::vector<int32_t> argmax(r.size());
    auto loss = [&] {
      maxpool_forward(out.data(), argmax.data(), in.data(), 2, s, o, size, stride, padding);
      return dot(out, r);
    };
    loss();
    std::vector<float> d_in(in.size(), 0.f);
    maxpool_backward(d_in.data(), r.data(), argmax.data(), r.size());
    expect_gradient("maxpool", in, d_in, loss, 1e-3f);
  }
  const Shape s{3, 2, 3};
  std::vector<float> in = random_vector(2 * s.size(), rng);
  const std::vector<float> r = random_vector(2 * s.size() * 4, rng);
  auto up_loss = [&] {
    std::vector<float> out(r.size());
    upsample_forward(out.data(), in.data(), 2, s, 2, 1.5f);
    return dot(out, r);
  };
  std::vector<float> d_in(in.size(), 0.f);
  upsample_backward(d_in.data(), r.data(), 2, s, 2, 1.5f);
  expect_gradient("upsample", in, d_in, up_loss);

  std::vector<float> a = random_vector(2 * 6, rng), b = random_vector(2 * 4, rng);
  const std::vector<float> rr = random_vector(20, rng);
  auto route_loss = [&] {
    std::vector<float> out(20);
    route_forward(out.data(), {a.data(), b.data()}, {6, 4}, 2);
    return dot(out, rr);
  };
  std::vector<float> d_a(a.size(), 0.f), d_b(b.size(), 0.f);
  route_backward({d_a.data(), d_b.data()}, rr.data(), {6, 4}, 2);
  expect_gradient("route a", a, d_a, route_loss);
  expect_gradient("route b", b, d_b, route_loss);

  // AlexeyAB's groups=2, group_id=1: the second half of each part; the first half gets no gradient.
  const std::vector<float> rg = random_vector(10, rng);
  auto group_loss = [&] {
    std::vector<float> out(10);
    route_forward(out.data(), {a.data(), b.data()}, {6, 4}, 2, 2, 1);
    return dot(out, rg);
  };
  std::vector<float> g_a(a.size(), 0.f), g_b(b.size(), 0.f);
  route_backward({g_a.data(), g_b.data()}, rg.data(), {6, 4}, 2, 2, 1);
  expect_gradient("route group a", a, g_a, group_loss);
  expect_gradient("route group b", b, g_b, group_loss);
  EXPECT_EQ(g_a[0], 0.f) << "channel slice 0 of image 0 is not routed";
  std::vector<float> first(10);
  route_forward(first.data(), {a.data(), b.data()}, {6, 4}, 2, 2, 1);
  EXPECT_EQ(first[0], a[3]) << "image 0: a's second half first";
  EXPECT_EQ(first[3], b[2]) << "then b's";
  EXPECT_EQ(first[5], a[6 + 3]) << "image 1";
}
