// Golden test against the original Darknet (Debian's libdarknet.so): the same cfg and weights give
// every layer's output within abs 1e-5 + rel 1e-4, for xYOLO with and without xnor=1, and the XNOR
// layers binarise exactly the same inputs.
#include <filesystem>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include "infer_support.h"
#include "test_support.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/infer/detector.h"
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
  decltype(&::get_network_boxes) get_network_boxes;
  decltype(&::do_nms_sort) do_nms_sort;
  decltype(&::free_detections) free_detections;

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
      d.get_network_boxes =
          reinterpret_cast<decltype(d.get_network_boxes)>(dlsym(so, "get_network_boxes"));
      d.do_nms_sort = reinterpret_cast<decltype(d.do_nms_sort)>(dlsym(so, "do_nms_sort"));
      d.free_detections =
          reinterpret_cast<decltype(d.free_detections)>(dlsym(so, "free_detections"));
      return d.parse_network_cfg && d.load_weights && d.set_batch_network && d.network_predict &&
                     d.free_network && d.get_network_boxes && d.do_nms_sort && d.free_detections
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

// Weights `xyolo train --network MEMBER` wrote (30 iterations on synthetic scenes, from the
// member's shipped base) load in Debian's darknet and give the same detections as our runtime on
// network-sized images (stretch and Darknet's letterbox coincide there): classes, probabilities
// and boxes after NMS. Each member of the family, its XNOR layers included, trains and exports.
void expect_trained_member_matches_darknet(const Darknet* dn, const std::string& member) {
  TempDir dir{"xyolo-golden-trained"};
  ASSERT_FALSE(synthetic_dataset(dir, 24, 6).empty());
  const CommandResult trained =
      run_xyolo("train " + dir.str("data") + " -o " + dir.str("run") + " --network " + member +
                " --iterations 30 --eval-every 1000it --quiet");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  std::string cfg = dir.str("run/model/model.cfg"), weights = dir.str("run/model/model.weights");
  network* theirs = dn->parse_network_cfg(cfg.data());
  dn->load_weights(theirs, weights.data());
  dn->set_batch_network(theirs, 1);
  xyolo::infer::Detector ours(cfg, weights);
  const float thresh = .1f;
  int compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path() / "data" / "images")) {
    if (entry.path().extension() != ".jpg" || compared >= 4) continue;
    const cv::Mat bgr = cv::imread(entry.path().string());
    ASSERT_EQ(bgr.cols, 256);
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    std::vector<float> input(3 * 256 * 256);
    xyolo::infer::prepare_input(rgb.data, 256, 256, 256, 256, false, input.data());
    const auto mine = ours.detect_input(input.data(), 256, 256, {thresh, .45f});
    dn->network_predict(theirs, input.data());
    int n = 0;
    detection* dets = dn->get_network_boxes(theirs, 256, 256, thresh, .5f, nullptr, 1, &n);
    dn->do_nms_sort(dets, n, 2, .45f);
    std::vector<std::array<float, 6>> a, b;  // class, probability, x1, y1, x2, y2
    for (const auto& d : mine)
      a.push_back({float(d.cls), d.confidence, d.box.x1, d.box.y1, d.box.x2, d.box.y2});
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < dets[i].classes; ++j)
        if (dets[i].prob[j] > thresh) {
          const box& r = dets[i].bbox;
          b.push_back({float(j), dets[i].prob[j], (r.x - r.w / 2) * 256, (r.y - r.h / 2) * 256,
                       (r.x + r.w / 2) * 256, (r.y + r.h / 2) * 256});
        }
    dn->free_detections(dets, n);
    std::sort(a.begin(), a.end()), std::sort(b.begin(), b.end());
    ASSERT_EQ(a.size(), b.size()) << entry.path();
    for (size_t k = 0; k < a.size(); ++k)
      for (int f = 0; f < 6; ++f)
        EXPECT_NEAR(a[k][f], b[k][f], f < 2 ? 1e-4 : 1e-2) << entry.path() << " detection " << k;
    ++compared;
  }
  EXPECT_EQ(compared, 4);
  dn->free_network(theirs);
}

}  // namespace

TEST(GoldenDarknet, TheXnorMemberTrainsAndGivesDarknetsDetections) {
  const Darknet* dn = Darknet::get();
  if (!dn) GTEST_SKIP() << "Debian's libdarknet.so is absent: golden test skipped";
  expect_trained_member_matches_darknet(dn, "xyolo-paper");
}

TEST(GoldenDarknet, TheFloatMemberTrainsAndGivesDarknetsDetections) {
  const Darknet* dn = Darknet::get();
  if (!dn) GTEST_SKIP() << "Debian's libdarknet.so is absent: golden test skipped";
  expect_trained_member_matches_darknet(dn, "xyolo-float");
}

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
