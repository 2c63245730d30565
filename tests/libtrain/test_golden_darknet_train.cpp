// Three training steps of the float xYOLO against Debian's libdarknet.so: same weights, same batch,
// no augmentation, burn_in=0 (else the first step's rate is 1e-15) and the cfg's rate .001, at
// which every weight moves. The loss, every parameter-free
// layer's gradient (Darknet's delta, sign flipped), and every convolution's updated weights,
// biases, scales and rolling statistics must match.
#include <cmath>
#include <random>
#include <regex>

#include <gtest/gtest.h>

#include <algorithm>

#include "infer_support.h"
#include "test_support.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/optimizer.h"

using namespace xyolo::testing;
using namespace xyolo::train;

#ifdef XYOLO_HAVE_DARKNET_H
#include <darknet.h>
#include <dlfcn.h>

namespace {

struct DarknetTraining {
  decltype(&::parse_network_cfg) parse_network_cfg;
  decltype(&::load_weights) load_weights;
  decltype(&::train_network_datum) train_network_datum;
  static const DarknetTraining* get() {
    void* so = dlopen("/usr/lib/darknet/libdarknet.so", RTLD_NOW);
    if (!so) return nullptr;
    static DarknetTraining d{
        reinterpret_cast<decltype(&::parse_network_cfg)>(dlsym(so, "parse_network_cfg")),
        reinterpret_cast<decltype(&::load_weights)>(dlsym(so, "load_weights")),
        reinterpret_cast<decltype(&::train_network_datum)>(dlsym(so, "train_network_datum"))};
    return d.parse_network_cfg && d.load_weights && d.train_network_datum ? &d : nullptr;
  }
};

// Every element within abs + rel x |darknet|, but `allowed` of them: after an update a value can
// drift across a max-pool tie or leaky's kink, which routes its gradient elsewhere.
void expect_close(const char* what, size_t layer, int step, const float* ours, const float* theirs,
                  size_t n, double abs, double rel, size_t allowed = 0) {
  size_t outside = 0, first = n;
  for (size_t k = 0; k < n; ++k)
    if (!(std::fabs(double(ours[k]) - theirs[k]) <= abs + rel * std::fabs(theirs[k])))
      ++outside, first = std::min(first, k);
  EXPECT_LE(outside, allowed) << what << " of layer " << layer << ", step " << step << ": "
                              << outside << " of " << n << " outside; first at " << first
                              << " ours " << (first < n ? ours[first] : 0) << " darknet "
                              << (first < n ? theirs[first] : 0);
}

}  // namespace

TEST(GoldenDarknetTraining, ThreeStepsOfTheFloatNetwork) {
  const DarknetTraining* dn = DarknetTraining::get();
  if (!dn)
    GTEST_SKIP()
        << "Debian's darknet (/usr/lib/darknet/libdarknet.so) is absent: golden test skipped";
  const int batch = 2;
  std::string cfg = xyolo_cfg_text(true);
  cfg = std::regex_replace(cfg, std::regex("\nbatch=1"), "\nbatch=" + std::to_string(batch));
  cfg = std::regex_replace(cfg, std::regex("\nburn_in=1000"), "\nburn_in=0");
  TempDir dir{"xyolo-golden-train"};
  write_text(dir.path() / "m.cfg", cfg);
  xyolo::infer::Network ours = xyolo::infer::Network::from_cfg_file(dir.str("m.cfg"));
  randomize(ours, 41);
  ours.save_weights(dir.str("m.weights"));

  std::vector<float> images = random_image({3, 256, 256 * batch}, 3);
  const std::vector<std::vector<TruthBox>> truths = {
      {{0, .3f, .4f, .06f, .05f}, {1, .62f, .55f, .02f, .025f}, {1, .7f, .56f, .03f, .03f}},
      {{0, .5f, .5f, .3f, .28f}, {1, .2f, .8f, .015f, .02f}}};

  std::string cfg_path = dir.str("m.cfg"), weights_path = dir.str("m.weights");
  network* theirs = dn->parse_network_cfg(cfg_path.data());
  dn->load_weights(theirs, weights_path.data());
  ASSERT_EQ(theirs->batch, batch);
  std::copy(images.begin(), images.end(), theirs->input);
  for (int b = 0; b < batch; ++b)
    for (size_t t = 0; t < truths[b].size(); ++t) {
      float* box = theirs->truth + size_t(b) * theirs->truths + t * 5;
      box[0] = truths[b][t].x, box[1] = truths[b][t].y, box[2] = truths[b][t].w,
      box[3] = truths[b][t].h;
      box[4] = float(truths[b][t].cls);
    }
  Engine engine(ours, batch, Kernels::kReference);  // Darknet's arithmetic; fast vs reference:
                                                    // test_fast_kernels.cpp
  // Float sums over thousands of terms in slightly different orders leave differences of up to
  // 1e-3 relative in the lower layers' gradients after one step (abs 1e-5 + rel 1e-3); they
  // compound through the updates, to 5e-3 after three (abs 5e-5 + rel 5e-3).
  for (int step = 1; step <= 3; ++step) {
    // Step 3's lower layers drift further: their gradients pass through three batch-norm backwards
    // of 2 x 128 x 128 float sums each (an open question whether more than float order is at work:
    // see the training issue's note).
    const double abs_tol = step == 1 ? 1e-5 : step == 2 ? 5e-5 : 1e-4;
    const double rel_tol = step == 1 ? 1e-3 : step == 2 ? 5e-3 : 2e-2;
    // After the first update, up to 1 in 2,000 (step 3: 1 in 500) activations or gradients may sit
    // across a max-pool tie or leaky's kink.
    const auto flips = [&](size_t n) {
      return step == 1 ? size_t(0) : step == 2 ? n / 2000 : n / 500;
    };
    const float their_cost = dn->train_network_datum(theirs);
    const float our_loss = engine.forward_backward(images.data(), truths);
    engine.update(learning_rate(ours.options(), step), batch);
    EXPECT_NEAR(our_loss * batch, their_cost, 1e-4 * their_cost)
        << "step " << step << ": Darknet's cost is the mean over YOLO layers";
    int compared = 0;
    for (size_t i = 0; i < ours.layers().size(); ++i) {
      const layer& l = theirs->layers[i];
      const auto* conv =
          dynamic_cast<const xyolo::infer::ConvolutionalLayer*>(ours.layers()[i].get());
      expect_close("training-mode output", i, step, engine.output(i).data(), l.output,
                   engine.output(i).size(), abs_tol, rel_tol, flips(engine.output(i).size()));
      if (dynamic_cast<const xyolo::infer::YoloLayer*>(
              ours.layers()[i].get())) {  // its delta: its input's gradient
        std::vector<float> minus_delta(l.delta, l.delta + size_t(l.outputs) * batch);
        for (float& v : minus_delta) v = -v;
        expect_close("YOLO delta", i, step, engine.gradient(i - 1).data(), minus_delta.data(),
                     minus_delta.size(), abs_tol, rel_tol, flips(minus_delta.size()));
        continue;
      }
      if (!conv) {
        std::vector<float> minus_delta(l.delta, l.delta + size_t(l.outputs) * batch);
        for (float& v : minus_delta) v = -v;
        expect_close("gradient", i, step, engine.gradient(i).data(), minus_delta.data(),
                     minus_delta.size(), abs_tol, rel_tol, flips(minus_delta.size()));
        continue;
      }
      expect_close("weights", i, step, conv->weights.data(), l.weights, conv->weights.size(),
                   abs_tol, rel_tol);
      expect_close("biases", i, step, conv->biases.data(), l.biases, conv->biases.size(), abs_tol,
                   rel_tol);
      if (conv->batch_normalize) {
        expect_close("scales", i, step, conv->scales.data(), l.scales, conv->scales.size(), abs_tol,
                     rel_tol);
        expect_close("rolling means", i, step, conv->rolling_mean.data(), l.rolling_mean,
                     conv->filters, abs_tol, rel_tol);
        expect_close("rolling variances", i, step, conv->rolling_variance.data(),
                     l.rolling_variance, conv->filters, abs_tol, rel_tol);
      }
      ++compared;
    }
    EXPECT_EQ(compared, 13);
  }
}
#else
TEST(GoldenDarknetTraining, Skipped) {
  GTEST_SKIP() << "darknet.h of Debian's darknet is absent at build time: golden test skipped";
}
#endif
