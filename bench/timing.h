// Median wall time of a callable, for the benchmark programs of bench/.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <vector>

namespace xyolo::bench {

// Runs `run` `warmup` times untimed, then `runs` times; returns the median in milliseconds.
inline double median_ms(const std::function<void()>& run, int runs, int warmup) {
  for (int i = 0; i < warmup; ++i) run();
  std::vector<double> ms;
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    run();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

}  // namespace xyolo::bench
