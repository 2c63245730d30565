#include "xyolo/infer/weights.h"

#include <cerrno>
#include <cstring>

#include <unistd.h>

#include <cstdio>

#include "xyolo/infer/error.h"

namespace xyolo::infer {

WeightsReader::WeightsReader(const std::string& path)
    : path_(path), file_(std::fopen(path.c_str(), "rb")) {
  if (!file_) throw ModelError(path, 0, "cannot open weights");
  int32_t version[3];
  if (std::fread(version, sizeof(int32_t), 3, file_) != 3)
    throw ModelError(path, 0, "weights header cut short");
  header_.major = version[0], header_.minor = version[1], header_.revision = version[2];
  if (header_.wide_seen()) {
    if (std::fread(&header_.seen, sizeof(uint64_t), 1, file_) != 1)
      throw ModelError(path, 0, "weights header cut short");
  } else {
    uint32_t seen = 0;
    if (std::fread(&seen, sizeof(uint32_t), 1, file_) != 1)
      throw ModelError(path, 0, "weights header cut short");
    header_.seen = seen;
  }
  const long start = std::ftell(file_);
  if (start >= 0 && std::fseek(file_, 0, SEEK_END) == 0) {
    const long end = std::ftell(file_);
    if (end >= start && std::fseek(file_, start, SEEK_SET) == 0) bytes_after_header_ = end - start;
  }
}

WeightsReader::~WeightsReader() {
  if (file_) std::fclose(file_);
}

void WeightsReader::read(std::vector<float>& into, size_t count, const char* what,
                         const std::string& cfg_file, int cfg_line) {
  into.resize(count);
  const size_t got = std::fread(into.data(), sizeof(float), count, file_);
  floats_read_ += got;
  if (got != count)
    throw ModelError(cfg_file, cfg_line,
                     "weights file " + path_ + " ends after " + std::to_string(floats_read_) +
                         " floats, in the " + what +
                         " of this layer (the cfg needs more: "
                         "a cfg/weights mismatch)");
}

void WeightsReader::finish(const std::string& cfg_file) {
  size_t extra = 0;
  float ignored;
  while (std::fread(&ignored, sizeof(float), 1, file_) == 1) ++extra;
  if (extra > 0)
    throw ModelError(cfg_file, 0,
                     "weights file " + path_ + " has " + std::to_string(extra) +
                         " floats more than the cfg's " + std::to_string(floats_read_) +
                         " (a cfg/weights mismatch)");
}

WeightsWriter::WeightsWriter(const std::string& path, const WeightsHeader& header)
    : path_(path), temporary_(path + ".tmp-" + std::to_string(getpid())) {
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (!file_)
    throw ModelError(path, 0, std::string("cannot write weights: ") + std::strerror(errno));
  const int32_t version[3] = {header.major, header.minor, header.revision};
  std::fwrite(version, sizeof(int32_t), 3, file_);
  if (header.wide_seen()) {
    std::fwrite(&header.seen, sizeof(uint64_t), 1, file_);
  } else {
    const uint32_t seen = uint32_t(header.seen);
    std::fwrite(&seen, sizeof(uint32_t), 1, file_);
  }
}

WeightsWriter::~WeightsWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(temporary_.c_str());
  }
}

void WeightsWriter::write(const std::vector<float>& values) {
  if (std::fwrite(values.data(), sizeof(float), values.size(), file_) != values.size())
    throw ModelError(path_, 0, std::string("cannot write weights: ") + std::strerror(errno));
}

void WeightsWriter::commit() {
  const bool ok = std::fflush(file_) == 0 && std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const int error = errno;  // before remove() can change it
    std::remove(temporary_.c_str());
    throw ModelError(path_, 0, std::string("cannot write weights: ") + std::strerror(error));
  }
}

}  // namespace xyolo::infer
