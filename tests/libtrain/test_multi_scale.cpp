// AlexeyAB's multi-scale training (random=1): his size rule computed by hand, the sizes drawn per
// block of 10 iterations from the seed, and the engine on a resized network against one built at
// that size.
#include <set>

#include <gtest/gtest.h>

#include "infer_support.h"
#include "xyolo/infer/cfg.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/multi_scale.h"

using namespace xyolo;
using namespace xyolo::train;
using namespace xyolo::testing;

namespace {

MultiScale at_256(double factor = 1.4) {
  MultiScale m;
  m.factor = factor, m.cfg = {256, 256}, m.step = 32;
  return m;
}

std::string with_random(std::string cfg, const std::string& value) {
  for (size_t at; (at = cfg.find("random=0")) != std::string::npos;)
    cfg.replace(at, 8, "random=" + value);
  return cfg;
}

}  // namespace

// round(r x 256 / 32 + 1) x 32: r = 1 gives 288 (his "+ 1"), 1.4 gives round(12.2) = 12 -> 384,
// 1/1.4 gives round(6.71) = 7 -> 224; r = 0.99 gives round(8.92) = 9 -> 288, larger than the cfg
// for a draw below 1, so the cfg's 256.
TEST(MultiScale, AlexeyABsSizeRuleByHand) {
  const MultiScale m = at_256();
  EXPECT_EQ(multi_scale_size_for(m, 1.0), (InputSize{288, 288}));
  EXPECT_EQ(multi_scale_size_for(m, 1.4), (InputSize{384, 384}));
  EXPECT_EQ(multi_scale_size_for(m, 1 / 1.4), (InputSize{224, 224}));
  EXPECT_EQ(multi_scale_size_for(m, 0.99), (InputSize{256, 256}));
  EXPECT_EQ(m.largest(), (InputSize{384, 384}));
  MultiScale portrait = at_256(1.2);
  portrait.cfg = {288, 384};  // round(1.2 x 9 + 1) = 12 -> 384; round(1.2 x 12 + 1) = 15 -> 480
  EXPECT_EQ(portrait.largest(), (InputSize{384, 480}));
  MultiScale tiny = at_256(8);
  tiny.cfg = {32, 32};  // round(32 / 8 / 32 + 1) = 1: never under one step
  EXPECT_EQ(multi_scale_size_for(tiny, 1.0 / 8), (InputSize{32, 32}));
}

// A budget's plan sets aside what its last 100 iterations at 384 cost beyond the recent pace: at
// 0.1 s a step on inputs of 288 x 288 on average, 100 x 0.1 x (384^2 / 288^2 - 1) = 7.78 s.
TEST(MultiScale, ThePlanSetsAsideTheLastBlocksExtraCost) {
  const MultiScale m = at_256();
  EXPECT_NEAR(final_block_extra_seconds(m, .1, 288.0 * 288), 100 * .1 * (16.0 / 9 - 1), 1e-9);
  EXPECT_EQ(final_block_extra_seconds(m, .1, 384.0 * 384), 0);             // already at the largest
  EXPECT_EQ(final_block_extra_seconds(m, .1, 0), 0);                       // no step yet
  EXPECT_EQ(final_block_extra_seconds(MultiScale{}, .1, 224.0 * 224), 0);  // off
}

// The first block and the last 100 iterations at the largest size; in between one size per block
// of 10, from 224 to 384, the same for the same seed whatever the order of the calls.
TEST(MultiScale, OneSizePerBlockFromTheSeed) {
  const MultiScale m = at_256();
  const int planned = 1000;
  // His check is at a block's first iteration: the block from 900 is drawn (900 > 1000 - 100 is
  // false), the one from 910 is the largest.
  for (int i : {0, 9, 910, 999}) EXPECT_EQ(multi_scale_size(m, 1, i, planned), m.largest()) << i;
  std::set<int> widths;
  for (int block = 1; block <= 90; ++block) {
    const InputSize size = multi_scale_size(m, 1, block * 10, planned);
    for (int i = block * 10 + 1; i < block * 10 + 10; ++i)
      EXPECT_EQ(multi_scale_size(m, 1, i, planned), size) << "iteration " << i;
    EXPECT_EQ(multi_scale_size(m, 1, block * 10 + 3, planned), size);
    EXPECT_EQ(size.width, size.height) << "a square cfg stays square";
    EXPECT_EQ(size.width % 32, 0);
    EXPECT_GE(size.width, 224);
    EXPECT_LE(size.width, 384);
    widths.insert(size.width);
  }
  EXPECT_GE(widths.size(), 4u) << "the draws cover the range";
  bool another = false;
  for (int block = 1; block < 90; ++block)
    another |= !(multi_scale_size(m, 2, block * 10, planned) ==
                 multi_scale_size(m, 1, block * 10, planned));
  EXPECT_TRUE(another) << "another seed, other sizes";
  const MultiScale off;
  EXPECT_EQ(multi_scale_size(off, 1, 50, planned), off.cfg);
}

TEST(MultiScale, ReadFromTheLastYoloAndTheNet) {
  const std::string cfg = xyolo_cfg_text(true);
  EXPECT_FALSE(multi_scale_of(infer::Network::from_cfg(infer::parse_cfg(cfg, "a.cfg"))).on());
  const MultiScale one =
      multi_scale_of(infer::Network::from_cfg(infer::parse_cfg(with_random(cfg, "1"), "b.cfg")));
  EXPECT_DOUBLE_EQ(one.factor, 1.4) << "random=1 is his 1.4";
  EXPECT_EQ(one.cfg, (InputSize{256, 256}));
  std::string stepped = with_random(cfg, "1.2");
  stepped.replace(stepped.find("[net]\n"), 6, "[net]\nresize_step=64\n");
  const MultiScale other =
      multi_scale_of(infer::Network::from_cfg(infer::parse_cfg(stepped, "c.cfg")));
  EXPECT_FLOAT_EQ(float(other.factor), 1.2f);
  EXPECT_EQ(other.step, 64);
}

// A step on a resized network: the loss and every gradient of a network built at that size with
// the same parameters; and back at the cfg's size, the original network's.
TEST(MultiScale, TheEngineOnAResizedNetworkIsTheNetworkAtThatSize) {
  std::string cfg = xyolo_cfg_text(true);
  cfg.replace(cfg.find("width=256"), 9, "width=128");
  cfg.replace(cfg.find("height=256"), 10, "height=128");
  std::string at_192x160 = cfg;
  at_192x160.replace(at_192x160.find("width=128"), 9, "width=192");
  at_192x160.replace(at_192x160.find("height=128"), 10, "height=160");
  infer::Network resized = infer::Network::from_cfg(infer::parse_cfg(cfg, "a.cfg"));
  infer::Network built = infer::Network::from_cfg(infer::parse_cfg(at_192x160, "b.cfg"));
  infer::Network original = infer::Network::from_cfg(infer::parse_cfg(cfg, "c.cfg"));
  randomize(resized, 3), randomize(built, 3), randomize(original, 3);
  const int batch = 2;
  Engine a(resized, batch, Kernels::kReference), b(built, batch, Kernels::kReference),
      c(original, batch, Kernels::kReference);
  const std::vector<std::vector<TruthBox>> truths = {{{0, .4f, .5f, .1f, .2f}},
                                                     {{1, .7f, .3f, .3f, .1f}}};
  const auto images = [&](int w, int h) {
    std::vector<float> out;
    for (int k = 0; k < batch; ++k) {
      const std::vector<float> one = random_image({3, h, w}, 11 + k);
      out.insert(out.end(), one.begin(), one.end());
    }
    return out;
  };
  a.resize_input(192, 160);
  const std::vector<float> large = images(192, 160), small = images(128, 128);
  EXPECT_EQ(a.forward_backward(large.data(), truths), b.forward_backward(large.data(), truths));
  for (size_t i = 0; i < resized.layers().size(); ++i) {
    EXPECT_EQ(a.output(i), b.output(i)) << "layer " << i;
    EXPECT_EQ(a.weight_gradient(i), b.weight_gradient(i)) << "layer " << i;
  }
  // Back at 128 (the gradients of the step above are still held, as the update would use them).
  a.resize_input(128, 128);
  a.update(0, batch), c.update(0, batch);  // zero the gradients of both
  EXPECT_EQ(a.forward_backward(small.data(), truths), c.forward_backward(small.data(), truths));
  for (size_t i = 0; i < resized.layers().size(); ++i)
    EXPECT_EQ(a.weight_gradient(i), c.weight_gradient(i)) << "layer " << i;
}
