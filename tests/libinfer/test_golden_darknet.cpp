// Golden test against the original Darknet (Debian's libdarknet.so): the same cfg and weights give
// every layer's output within abs 1e-5 + rel 1e-4, for xYOLO with and without xnor=1, and the XNOR
// layers binarise exactly the same inputs.
#include <filesystem>

#include <gtest/gtest.h>

#include "infer_support.h"
#include "test_support.h"
#include "xyolo/infer/network.h"

using namespace xyolo::testing;
using xyolo::infer::Network;

#ifdef XYOLO_HAVE_DARKNET_H
#include <darknet.h>
#include <dlfcn.h>

namespace {

// libdarknet.so, loaded at run time so the suite builds and skips where the package is absent.
struct Darknet {
  decltype(&::parse_network_cfg) parse_network_cfg;
  decltype(&::load_weights) load_weights;
  decltype(&::set_batch_network) set_batch_network;
  decltype(&::network_predict) network_predict;
  decltype(&::free_network) free_network;

  static const Darknet* get() {
    static const Darknet* loaded = []() -> const Darknet* {
      void* so = dlopen("/usr/lib/darknet/libdarknet.so", RTLD_NOW);
      if (!so) return nullptr;
      static Darknet d;
      d.parse_network_cfg =
          reinterpret_cast<decltype(d.parse_network_cfg)>(dlsym(so, "parse_network_cfg"));
      d.load_weights = reinterpret_cast<decltype(d.load_weights)>(dlsym(so, "load_weights"));
      d.set_batch_network =
          reinterpret_cast<decltype(d.set_batch_network)>(dlsym(so, "set_batch_network"));
      d.network_predict =
          reinterpret_cast<decltype(d.network_predict)>(dlsym(so, "network_predict"));
      d.free_network = reinterpret_cast<decltype(d.free_network)>(dlsym(so, "free_network"));
      return d.parse_network_cfg && d.load_weights && d.set_batch_network && d.network_predict &&
                     d.free_network
                 ? &d
                 : nullptr;
    }();
    return loaded;
  }
};

void expect_same_as_darknet(bool float_variant) {
  const Darknet* dn = Darknet::get();
  if (!dn)
    GTEST_SKIP()
        << "Debian's darknet (/usr/lib/darknet/libdarknet.so) is absent: golden test skipped";
  TempDir dir{"xyolo-golden"};
  write_text(dir.path() / "model.cfg", xyolo_cfg_text(float_variant));
  Network ours = Network::from_cfg_file(dir.str("model.cfg"));
  randomize(ours, float_variant ? 11 : 12);
  ours.save_weights(dir.str("model.weights"));

  std::string cfg = dir.str("model.cfg"), weights = dir.str("model.weights");
  network* theirs = dn->parse_network_cfg(cfg.data());
  dn->load_weights(theirs, weights.data());
  dn->set_batch_network(theirs, 1);
  std::vector<float> image = random_image(ours.input_shape(), 5);
  std::vector<float> input = image;  // darknet may write into its input
  dn->network_predict(theirs, input.data());
  ours.forward(image.data());

  ASSERT_EQ(size_t(theirs->n), ours.layers().size());
  int xnor_layers = 0;
  for (size_t i = 0; i < ours.layers().size(); ++i) {
    const layer& l = theirs->layers[i];
    const auto& mine = *ours.layers()[i];
    ASSERT_EQ(size_t(l.outputs), mine.out_shape.size()) << "layer " << i;
    const Mismatch m = compare(ours.output(i), l.output, size_t(l.outputs), 1e-5, 1e-4);
    EXPECT_LE(m.worst, 1.0) << "layer " << i << " (" << mine.summary() << "): at " << m.index
                            << " ours " << m.ours << " darknet " << m.reference;
    if (l.xnor) {
      ++xnor_layers;
      const float* in = mine.sources[0] < 0 ? image.data() : ours.output(size_t(mine.sources[0]));
      size_t flips = 0;
      for (int k = 0; k < l.inputs; ++k) flips += (in[k] > 0 ? 1.f : -1.f) != l.binary_input[k];
      EXPECT_EQ(flips, 0u) << "layer " << i << " binarised its input differently";
    }
  }
  EXPECT_EQ(xnor_layers, float_variant ? 0 : 4);
  dn->free_network(theirs);
}

}  // namespace

TEST(GoldenDarknet, XyoloFloatEveryLayer) {
  expect_same_as_darknet(true);
}
TEST(GoldenDarknet, XyoloXnorEveryLayer) {
  expect_same_as_darknet(false);
}
#else
TEST(GoldenDarknet, Skipped) {
  GTEST_SKIP() << "darknet.h of Debian's darknet is absent at build time: golden tests skipped";
}
#endif
