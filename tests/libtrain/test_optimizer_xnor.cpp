#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "xyolo/infer/cfg.h"
#include "xyolo/train/augment_from_cfg.h"
#include "xyolo/train/optimizer.h"
#include "xyolo/train/xnor.h"

using namespace xyolo::train;
using namespace xyolo::infer;

TEST(Optimizer, DarknetsSgdWithMomentumAndDecay) {
  std::vector<float> w = {1.f, -2.f}, g = {.5f, .25f}, v;
  // B = 4 images, rate .1, momentum .9, decay .01:
  // v = -g - .04 w = {-.54, -.17}; w += .025 v = {.9865, -2.00425}; v *= .9
  sgd_update(w, g, v, .1f, .9f, .01f, 4);
  EXPECT_FLOAT_EQ(w[0], 1 + .025f * -.54f);
  EXPECT_FLOAT_EQ(w[1], -2 + .025f * -.17f);
  EXPECT_FLOAT_EQ(v[0], .9f * -.54f);
  EXPECT_EQ(g, (std::vector<float>{0, 0})) << "gradients are zeroed once used";
  g = {.5f, .25f};
  const float w0 = w[0], v0 = v[0];
  sgd_update(w, g, v, .1f, .9f, .01f, 4);
  EXPECT_FLOAT_EQ(w[0], w0 + .025f * (v0 - .5f - .04f * w0)) << "momentum carries the last step";
}

TEST(Optimizer, BurnInAndSteps) {
  NetOptions net;
  net.learning_rate = .001f;
  net.burn_in = 1000;
  net.power = 4;
  net.policy = "steps";
  net.steps = {4800, 5400};
  net.scales = {.1f, .1f};
  EXPECT_FLOAT_EQ(learning_rate(net, 1), .001f * std::pow(1.f / 1000, 4.f))
      << "burn-in makes the first rate ~1e-15";
  EXPECT_FLOAT_EQ(learning_rate(net, 500), .001f * .0625f);
  EXPECT_FLOAT_EQ(learning_rate(net, 1000), .001f);
  EXPECT_FLOAT_EQ(learning_rate(net, 4799), .001f);
  EXPECT_FLOAT_EQ(learning_rate(net, 4800), .0001f) << "the scale applies from the step on";
  EXPECT_FLOAT_EQ(learning_rate(net, 5400), .00001f);
  net.policy = "constant";
  EXPECT_FLOAT_EQ(learning_rate(net, 6000), .001f);
}

TEST(Xnor, ForwardEqualsTheRuntimeKernel) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  ConvShape s;
  s.batch = 1, s.in = {70, 6, 5}, s.size = 3, s.padding = 1, s.out = {5, 6, 5};
  const Cfg cfg =
      parse_cfg("[convolutional]\nxnor=1\nfilters=5\nsize=3\npad=1\nactivation=linear\n", "t.cfg");
  ConvolutionalLayer runtime(cfg.sections[0]);
  runtime.in_shapes = {s.in};
  runtime.plan({s.in});
  runtime.allocate();
  for (float& w : runtime.weights) w = u(rng);
  runtime.prepare();
  std::vector<float> x(s.in.size());
  for (float& v : x) v = u(rng);
  std::vector<float> expected(s.out.size());
  runtime.forward({x.data()}, expected.data());
  std::vector<float> bx, bw, out(s.out.size()), columns;
  binarize_input(bx, x.data(), x.size());
  binarize_weights(bw, runtime.weights, 5);
  conv2d_forward(out.data(), bx.data(), bw.data(), s, columns);
  for (size_t i = 0; i < out.size(); ++i)
    EXPECT_NEAR(out[i], expected[i], 1e-4 + 1e-5 * std::fabs(expected[i])) << i;
}

TEST(Xnor, StraightThroughGradientMatchesItsDefinition) {
  // Definition: dL/dw = dL/d(binary weights) (mean|w| constant); dL/dx = dL/d(binary input) x 1{|x|
  // < 1}.
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-2, 2);
  ConvShape s;
  s.batch = 2, s.in = {3, 5, 4}, s.size = 3, s.padding = 1, s.out = {2, 5, 4};
  std::vector<float> x(s.batch * s.in.size()), w(2 * s.patch()), r(s.batch * s.out.size());
  for (auto* v : {&x, &w, &r})
    for (float& e : *v) e = u(rng);
  std::vector<float> bx, bw, columns;
  binarize_input(bx, x.data(), x.size());
  binarize_weights(bw, w, 2);
  std::vector<float> d_x(x.size(), 0.f), d_w(w.size(), 0.f);
  xnor_conv2d_backward(d_x.data(), d_w.data(), r.data(), x.data(), bx, bw, s, columns);
  // dL/d(binary input) and dL/d(binary weights) by finite differences of L = r . conv(bx, bw),
  // linear in each.
  auto loss = [&] {
    std::vector<float> out(r.size());
    conv2d_forward(out.data(), bx.data(), bw.data(), s, columns);
    double total = 0;
    for (size_t i = 0; i < r.size(); ++i) total += double(r[i]) * out[i];
    return total;
  };
  int masked = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const float keep = bx[i];
    bx[i] = keep + .5f;
    const double up = loss();
    bx[i] = keep - .5f;
    const double down = loss();
    bx[i] = keep;
    const double expected = std::fabs(x[i]) < 1 ? (up - down) : 0;
    masked += std::fabs(x[i]) >= 1;
    EXPECT_NEAR(d_x[i], expected, 1e-3) << i;
  }
  EXPECT_GT(masked, 0) << "some inputs are outside (-1, 1): their gradient is cut";
  for (size_t i = 0; i < w.size(); ++i) {
    const float keep = bw[i];
    bw[i] = keep + .5f;
    const double up = loss();
    bw[i] = keep - .5f;
    const double down = loss();
    bw[i] = keep;
    EXPECT_NEAR(d_w[i], up - down, 1e-3) << i;
  }
}

TEST(AugmentFromCfg, TheProjectsCfgMapsOntoTheAugmentation) {
  std::ifstream in(std::string(XYOLO_SOURCE_DIR) + "/examples/xyolo.cfg");
  std::stringstream text;
  text << in.rdbuf();
  std::string cfg = text.str();
  cfg.replace(cfg.rfind("jitter=.3"), 9, "jitter=.2");  // the last [yolo]'s jitter is the one read
  const Network net = Network::from_cfg(parse_cfg(cfg, "xyolo.cfg"));
  const xyolo::dataset::AugmentConfig a = augment_config_from(net);
  EXPECT_EQ(a.output.width, 256);
  EXPECT_EQ(a.output.height, 256);
  EXPECT_EQ(a.output.placement, xyolo::dataset::Placement::kStretch);
  EXPECT_FLOAT_EQ(float(a.photometric.hue), .1f);
  EXPECT_FLOAT_EQ(float(a.photometric.saturation), 1.5f);
  EXPECT_FLOAT_EQ(float(a.photometric.exposure), 1.5f);
  EXPECT_FLOAT_EQ(float(a.geometric.jitter), .2f);
  EXPECT_DOUBLE_EQ(a.geometric.flip, .5);
  EXPECT_DOUBLE_EQ(a.mosaic.probability, 0);
  // AlexeyAB's mosaic=1: a coin per batch.
  cfg.replace(cfg.find("[net]"), 5, "[net]\nmosaic=1");
  EXPECT_DOUBLE_EQ(
      augment_config_from(Network::from_cfg(parse_cfg(cfg, "xyolo.cfg"))).mosaic.probability, .5);
  // AlexeyAB's resize (yolov4-tiny.cfg's 1.5), read from the last [yolo] as jitter is.
  EXPECT_DOUBLE_EQ(a.geometric.resize, 1);
  cfg.replace(cfg.rfind("jitter=.2"), 9, "jitter=.2\nresize=1.5");
  EXPECT_FLOAT_EQ(
      float(augment_config_from(Network::from_cfg(parse_cfg(cfg, "xyolo.cfg"))).geometric.resize),
      1.5f);
}
