#include "xyolo/dataset/progress.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace xyolo::dataset {

Progress::Progress(std::string label, size_t total, std::ostream* out)
    : label_(std::move(label)),
      total_(total),
      out_(out),
      terminal_(out == &std::cerr && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  finish();
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(size_t n) {
  done_ += n;
  if (!out_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  if (since < (terminal_ ? 0.2 : 5.0)) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_ || !out_) return;
  finished_ = true;
  draw(true);
}

void Progress::draw(bool final) {
  const size_t done = done_.load();
  const double elapsed = elapsed_seconds();
  const double rate = elapsed > 0 ? double(done) / elapsed : 0;
  char line[256];
  if (final) {
    std::snprintf(line, sizeof line, "%s: %zu/%zu in %.2f s, %.0f/s", label_.c_str(), done, total_,
                  elapsed, rate);
  } else {
    const double left = rate > 0 ? double(total_ - std::min(done, total_)) / rate : 0;
    std::snprintf(line, sizeof line, "%s: %zu/%zu (%.0f%%), %.0f/s, %.1f s left", label_.c_str(),
                  done, total_, total_ ? 100.0 * double(done) / double(total_) : 100.0, rate, left);
  }
  if (terminal_)
    *out_ << "\r\033[K" << line << (final ? "\n" : "") << std::flush;
  else
    *out_ << line << "\n" << std::flush;
}

}  // namespace xyolo::dataset
