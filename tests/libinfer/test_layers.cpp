// The layers' fast paths against the windows and copies their definitions describe, on maps of
// every parity (the fast paths are chosen by size, stride and padding, and end rows and columns
// differently).
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <random>

#include "xyolo/infer/network.h"

using namespace xyolo::infer;

namespace {

// A network of one layer on a w x h x 3 input, and its output for a random input.
struct OneLayer {
  Network net;
  std::vector<float> input;
  OneLayer(const std::string& layer, int w, int h)
      : net(Network::from_cfg(parse_cfg("[net]\nwidth=" + std::to_string(w) + "\nheight=" +
                                            std::to_string(h) + "\nchannels=3\n" + layer,
                                        "one.cfg"))),
        input(size_t(3) * w * h) {
    std::mt19937 rng(w * 131 + h);
    std::uniform_real_distribution<float> value(-1, 1);
    for (float& v : input) v = value(rng);
    net.forward(input.data());
  }
  float in(int c, int y, int x) const {
    const Shape s = net.input_shape();
    return input[(size_t(c) * s.h + y) * s.w + x];
  }
  const float* out() const { return net.output(0); }
  Shape out_shape() const { return net.layers()[0]->out_shape; }
};

// Darknet's max-pool window: it starts at -padding / 2; taps outside the map do not count.
float window_max(const OneLayer& l, int c, int y, int x, int size, int stride, int padding) {
  const Shape s = l.net.input_shape();
  float best = -FLT_MAX;
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) {
      const int iy = y * stride - padding / 2 + i, ix = x * stride - padding / 2 + j;
      if (iy >= 0 && iy < s.h && ix >= 0 && ix < s.w) best = std::max(best, l.in(c, iy, ix));
    }
  return best;
}

void expect_max_pool(int size, int stride, int padding, int w, int h) {
  const OneLayer l("[maxpool]\nsize=" + std::to_string(size) + "\nstride=" +
                       std::to_string(stride) + "\npadding=" + std::to_string(padding) + "\n",
                   w, h);
  const Shape o = l.out_shape();
  ASSERT_EQ(o.w, (w + padding - size) / stride + 1);
  for (int c = 0; c < o.c; ++c)
    for (int y = 0; y < o.h; ++y)
      for (int x = 0; x < o.w; ++x)
        ASSERT_EQ(l.out()[(size_t(c) * o.h + y) * o.w + x],
                  window_max(l, c, y, x, size, stride, padding))
            << size << "x" << size << "/" << stride << " padding " << padding << " on " << w << "x"
            << h << " at channel " << c << ", (" << x << ", " << y << ")";
}

}  // namespace

TEST(Layers, MaxPoolTakesEachWindowsLargest) {
  for (int w : {1, 2, 7, 8, 17, 36})
    for (int h : {1, 2, 9, 12}) {
      expect_max_pool(2, 2, 1, w, h);  // Darknet's default padding: the fast path where even
      expect_max_pool(2, 1, 1, w, h);  // xyolo's layer 11: the map keeps its size
      expect_max_pool(2, 2, 0, w, h);
      expect_max_pool(3, 1, 2, w, h);  // the generic loop
      expect_max_pool(3, 2, 1, w, h);
    }
}

TEST(Layers, UpsampleRepeatsEachValueStrideTimes) {
  for (int stride : {1, 2, 3})
    for (int w : {1, 5, 8}) {
      const int h = w + 1;
      const OneLayer l("[upsample]\nstride=" + std::to_string(stride) + "\nscale=0.5\n", w, h);
      const Shape o = l.out_shape();
      ASSERT_EQ(o, (Shape{3, h * stride, w * stride}));
      for (int c = 0; c < o.c; ++c)
        for (int y = 0; y < o.h; ++y)
          for (int x = 0; x < o.w; ++x)
            ASSERT_EQ(l.out()[(size_t(c) * o.h + y) * o.w + x],
                      .5f * l.in(c, y / stride, x / stride))
                << "x" << stride << " on " << w << "x" << h << " at (" << x << ", " << y << ")";
    }
}
