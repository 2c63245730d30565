// A one-line progress display with rate and time left, for long work over many items.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <mutex>
#include <string>

namespace xyolo::dataset {

// Thread-safe: workers call advance(); the line is redrawn at most every 0.2 s on a terminal
// (every 5 s otherwise, so logs stay short). Prints nothing when `out` is null.
class Progress {
 public:
  Progress(std::string label, size_t total, std::ostream* out);
  ~Progress();
  void advance(size_t n = 1);
  // Prints the final line ("label: N/N in T s, R/s").
  void finish();
  double elapsed_seconds() const;

 private:
  void draw(bool final);
  std::string label_;
  size_t total_;
  std::ostream* out_;
  bool terminal_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool finished_ = false;
};

}  // namespace xyolo::dataset
