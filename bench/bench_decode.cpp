// The decoding's worst case: frame -> boxes with random weights (every anchor of an unsure model
// passes --thresh 0.25) against the same frame at --thresh 0.999 (the network alone, nearly), in
// one run, one thread, for each cfg given. Issue 17's bound: at most 1.3x with the default cap.
// Usage: bench_decode [runs] CFG...   (bench/run_decode_bench.sh)
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "infer_support.h"
#include "timing.h"
#include "xyolo/infer/detector.h"
#include "xyolo/infer/kernels.h"

using namespace xyolo::infer;

int main(int argc, char** argv) {
  if (argc < 3) return std::fprintf(stderr, "usage: bench_decode RUNS CFG...\n"), 2;
  const int runs = std::atoi(argv[1]);
  std::printf("kernel %s, 1 thread, median of %d runs\n", kernels::active_kernel(), runs);
  std::printf("%-28s %9s %9s %9s %9s %7s %7s %9s\n", "cfg", "0.999 ms", ".25 ms", ".25 nocap",
              ".005 nocap", "ratio", "boxes", "uncapped");
  for (int a = 2; a < argc; ++a) {
    Network net = Network::from_cfg_file(argv[a]);
    xyolo::testing::randomize(net, 5);
    Detector detector(std::move(net));
    // A network-sized frame, so that preparing it is a conversion and the ratio is the decoding's.
    const int w = detector.network().options().width, h = detector.network().options().height;
    std::mt19937 rng(1);
    std::vector<uint8_t> rgb(size_t(w) * h * 3);
    for (auto& v : rgb) v = uint8_t(rng());
    std::vector<Detection> out;
    const auto ms = [&](Thresholds t) {
      return xyolo::bench::median_ms(
          [&] {
            detector.detect({rgb.data(), w, h}, out, t);
          },
          runs, runs / 10 + 5);
    };
    const double sure = ms({.999f, .45f}), unsure = ms({.25f, .45f});
    const size_t boxes = out.size();
    const double uncapped = ms({.25f, .45f, 0});
    const size_t uncapped_boxes = out.size();
    const double pr_curve = ms({.005f, .45f, 0});
    std::printf("%-28s %9.3f %9.3f %9.3f %9.3f %7.2f %7zu %9zu\n",
                std::string(argv[a]).substr(std::string(argv[a]).rfind('/') + 1).c_str(), sure,
                unsure, uncapped, pr_curve, unsure / sure, boxes, uncapped_boxes);
  }
  return 0;
}
