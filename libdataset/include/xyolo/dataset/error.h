// Errors in input files. Every problem a user can cause names the file and line it comes from.
#pragma once

#include <stdexcept>
#include <string>

namespace xyolo::dataset {

// Where something came from: a file and a 1-based line (0 when the file as a whole is meant).
struct SourceLocation {
  std::string file;
  int line = 0;
  // "file:line" or "file".
  std::string str() const;
};

// An error in the caller's input. what() reads "FILE:LINE: MESSAGE", ready for a one-line report.
class InputError : public std::runtime_error {
 public:
  InputError(SourceLocation where, const std::string& message);
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

}  // namespace xyolo::dataset
