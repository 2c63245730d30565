#include "xyolo/dataset/error.h"

namespace xyolo::dataset {

std::string SourceLocation::str() const {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

InputError::InputError(SourceLocation where, const std::string& message)
    : std::runtime_error(where.str() + ": " + message),
      where_(std::move(where)),
      message_(message) {}

}  // namespace xyolo::dataset
