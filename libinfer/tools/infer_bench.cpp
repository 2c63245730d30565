// Latency of the xYOLO network on this CPU with nothing but libinfer (for the robot or an
// emulator): median of repeated forward passes, as JSON with the kernel that ran.
// Usage: infer_bench XYOLO_CFG [runs]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "xyolo/infer/kernels.h"
#include "xyolo/infer/network.h"

int main(int argc, char** argv) {
  if (argc < 2) return std::fprintf(stderr, "usage: %s XYOLO_CFG [runs]\n", argv[0]), 2;
  const int runs = argc > 2 ? std::atoi(argv[2]) : 50;
  try {
    xyolo::infer::Network net = xyolo::infer::Network::from_cfg_file(argv[1]);
    std::vector<float> input(net.input_shape().size(), .5f);
    for (int i = 0; i < 3; ++i) net.forward(input.data());
    std::vector<double> ms;
    for (int i = 0; i < runs; ++i) {
      const auto start = std::chrono::steady_clock::now();
      net.forward(input.data());
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
    std::printf("{\"ms_per_frame\": %.4f, \"fps\": %.1f, \"threads\": 1, \"kernel\": \"%s\"}\n",
                ms[ms.size() / 2], 1000 / ms[ms.size() / 2],
                xyolo::infer::kernels::active_kernel());
  } catch (const std::exception& e) {
    return std::fprintf(stderr, "%s\n", e.what()), 1;
  }
  return 0;
}
