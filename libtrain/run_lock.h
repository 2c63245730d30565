// One `xyolo train` per run folder: an exclusive flock(2) on RUN/.lock, held while the run lives.
// The kernel drops it when the process ends, however it ends, so a killed run leaves no stale lock.
#pragma once

#include <filesystem>

namespace xyolo::train {

class RunLock {
 public:
  // Throws std::runtime_error naming the folder (and the holder's pid) when another process holds
  // it. The folder must exist.
  explicit RunLock(const std::filesystem::path& folder);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace xyolo::train
