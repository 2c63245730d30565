// Errors in a model's files (cfg, weights, names): each names the file and, where there is one, the
// cfg line. libinfer has no dependency, so it has its own error type.
#pragma once

#include <stdexcept>
#include <string>

namespace xyolo::infer {

class ModelError : public std::runtime_error {
 public:
  // what() reads "FILE:LINE: MESSAGE" (or "FILE: MESSAGE" when line is 0).
  ModelError(const std::string& file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

}  // namespace xyolo::infer
