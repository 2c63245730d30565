#include "xyolo/infer/error.h"

namespace xyolo::infer {

ModelError::ModelError(const std::string& file, int line, const std::string& message)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : "") + ": " + message),
      file_(file),
      line_(line) {}

}  // namespace xyolo::infer
