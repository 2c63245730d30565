// Darknet's .weights: int32 major, minor, revision, then `seen` (uint64 when major*10+minor >= 2
// and both < 1000, else uint32), then per layer in cfg order its float32 parameters (convolutional:
// biases[n], with batch-norm scales[n], rolling_mean[n], rolling_variance[n], then weights
// [n][c][k][k]; XNOR layers store real-valued weights too). Little-endian.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace xyolo::infer {

struct WeightsHeader {
  int32_t major = 0, minor = 2, revision = 0;
  uint64_t seen = 0;  // images trained on
  // In 64 bits: a hostile header's major * 10 overflowed int (found by fuzz_weights).
  bool wide_seen() const {
    return int64_t(major) * 10 + minor >= 2 && major < 1000 && minor < 1000;
  }
};

class WeightsReader {
 public:
  explicit WeightsReader(const std::string& path);
  ~WeightsReader();
  const WeightsHeader& header() const { return header_; }
  // Bytes after the header, what the layers' floats must fill exactly; -1 when the file cannot
  // tell (a pipe): then read() and finish() find a mismatch as they go.
  int64_t bytes_after_header() const { return bytes_after_header_; }
  const std::string& path() const { return path_; }
  // Reads count floats for `what` of the layer at cfg_line; throws ModelError when the file ends.
  void read(std::vector<float>& into, size_t count, const char* what, const std::string& cfg_file,
            int cfg_line);
  // Throws ModelError when bytes are left over (the cfg describes a smaller network).
  void finish(const std::string& cfg_file);

 private:
  std::string path_;
  FILE* file_ = nullptr;
  WeightsHeader header_;
  size_t floats_read_ = 0;
  int64_t bytes_after_header_ = -1;
};

class WeightsWriter {
 public:
  // Writes to a temporary file; commit() renames it to `path`.
  WeightsWriter(const std::string& path, const WeightsHeader& header);
  ~WeightsWriter();
  void write(const std::vector<float>& values);
  void commit();

 private:
  std::string path_, temporary_;
  FILE* file_ = nullptr;
};

}  // namespace xyolo::infer
