// Runtime latency against the peers, all in one run on the same machine, single thread, batch 1,
// one 256x256 frame: ours (frame -> final boxes, and the network alone), Debian's darknet
// (network_predict, loaded with dlopen), OpenCV DNN's Darknet importer (float variant: it ignores
// xnor=1) and OpenCV DNN on our ONNX export (both variants, XNOR layers exact).
// Usage: bench_runtime DIR [runs]  with DIR/{xnor,float}.cfg and DIR/{xnor,float}.weights, and
// DIR/{xnor,float}.onnx where present (bench/run_runtime_bench.sh makes them by training Debian's
// darknet briefly, then `xyolo export`).
#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "timing.h"
#include "xyolo/dataset/synth.h"
#include "xyolo/infer/detector.h"
#include "xyolo/infer/kernels.h"

namespace {

double median_ms(const std::function<void()>& run, int runs) {
  return xyolo::bench::median_ms(run, runs, std::max(5, runs / 10));
}

// OpenCV DNN's forward of every output of `net` on `blob`, one thread.
double opencv_ms(cv::dnn::Net& net, const cv::Mat& blob, int runs) {
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  const auto outputs = net.getUnconnectedOutLayersNames();
  std::vector<cv::Mat> out;
  return median_ms(
      [&] {
        net.setInput(blob);
        net.forward(out, outputs);
      },
      runs);
}

// The few libdarknet.so entry points needed, by their C signatures in darknet.h.
struct Darknet {
  void* (*parse_network_cfg)(char*);
  void (*load_weights)(void*, char*);
  void (*set_batch_network)(void*, int);
  float* (*network_predict)(void*, float*);
  // XYOLO_DARKNET_LIB: another build of the same source (e.g. without OpenCV, for valgrind).
  static Darknet* load() {
    const char* path = std::getenv("XYOLO_DARKNET_LIB");
    void* so = dlopen(path ? path : "/usr/lib/darknet/libdarknet.so", RTLD_NOW);
    if (!so) return nullptr;
    static Darknet d;
    d.parse_network_cfg = reinterpret_cast<void* (*)(char*)>(dlsym(so, "parse_network_cfg"));
    d.load_weights = reinterpret_cast<void (*)(void*, char*)>(dlsym(so, "load_weights"));
    d.set_batch_network = reinterpret_cast<void (*)(void*, int)>(dlsym(so, "set_batch_network"));
    d.network_predict = reinterpret_cast<float* (*)(void*, float*)>(dlsym(so, "network_predict"));
    return &d;
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_runtime DIR [runs]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int runs = argc > 2 ? std::atoi(argv[2]) : 300;
  cv::setNumThreads(1);
  std::mt19937_64 rng(1);
  cv::Mat bgr = xyolo::dataset::FlatSceneRenderer(256, 256).render(rng).image, rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  std::vector<float> input(3 * 256 * 256);
  xyolo::infer::prepare_input(rgb.data, 256, 256, 256, 256, false, input.data());
  // XYOLO_BENCH_PEERS: all (default), darknet (no OpenCV) or none.
  const char* peers = std::getenv("XYOLO_BENCH_PEERS");
  const bool with_peers = !peers || std::string(peers) != "none";
  const bool with_opencv = !peers || std::string(peers) == "all";
  Darknet* darknet = with_peers ? Darknet::load() : nullptr;
  std::printf("kernel: %s; %d timed runs each; medians in ms\n",
              xyolo::infer::kernels::active_kernel(), runs);
  std::printf("%-6s %12s %12s %12s %12s %12s %9s %9s %9s\n", "cfg", "ours e2e", "ours net",
              "darknet", "opencv", "cv onnx", "dn/ours", "cv/ours", "onnx/net");
  for (const std::string variant : {"xnor", "float"}) {
    std::string cfg = dir + "/" + variant + ".cfg", weights = dir + "/" + variant + ".weights";
    xyolo::infer::Detector detector(cfg, weights);
    const double ours = median_ms([&] { detector.detect(rgb.data, 256, 256); }, runs);
    const double ours_net = median_ms([&] { detector.network().forward(input.data()); }, runs);
    double dn = 0, cv_ms = 0, onnx_ms = 0;
    if (darknet) {
      void* net = darknet->parse_network_cfg(cfg.data());
      darknet->load_weights(net, weights.data());
      darknet->set_batch_network(net, 1);
      std::vector<float> copy = input;
      dn = median_ms([&] { darknet->network_predict(net, copy.data()); }, std::max(20, runs / 10));
    }
    if (variant == "float" && with_opencv) {
      cv::dnn::Net net = cv::dnn::readNetFromDarknet(cfg, weights);
      cv_ms = opencv_ms(
          net,
          cv::dnn::blobFromImage(bgr, 1 / 255.0, cv::Size(256, 256), cv::Scalar(), true, false),
          runs);
    }
    const std::string onnx = dir + "/" + variant + ".onnx";
    if (with_opencv && std::ifstream(onnx)) {  // the network alone, as `ours net`
      cv::dnn::Net net = cv::dnn::readNetFromONNX(onnx);
      const int shape[] = {1, 3, 256, 256};
      onnx_ms = opencv_ms(net, cv::Mat(4, shape, CV_32F, input.data()), runs);
    }
    std::printf("%-6s %12.3f %12.3f %12.3f %12.3f %12.3f %9.1f %9.1f %9.1f\n", variant.c_str(),
                ours, ours_net, dn, cv_ms, onnx_ms, dn > 0 ? dn / ours : 0,
                cv_ms > 0 ? cv_ms / ours : 0, onnx_ms > 0 ? onnx_ms / ours_net : 0);
  }
  if (!darknet) std::printf("darknet: /usr/lib/darknet/libdarknet.so absent, not measured\n");
  return 0;
}
