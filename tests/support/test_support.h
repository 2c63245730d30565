// Helpers shared by the tests: where the real data is, temporary folders, running the xyolo
// command.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace xyolo::testing {

// ../shared/data/<relative>, or "" when it is absent (the caller skips).
std::string shared_data(const std::string& relative);

// Skips the current test with a clear message when ../shared/data/<relative> is absent.
#define XYOLO_REQUIRE_SHARED_DATA(var, relative)                   \
  const std::string var = ::xyolo::testing::shared_data(relative); \
  if (var.empty())                                                 \
  GTEST_SKIP() << "real data ../shared/data/" << (relative)        \
               << " is absent (a user's clone has no ../shared): test skipped"

// A fresh empty folder under the system temp dir, removed when the object goes.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "xyolo-test");
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string str(const std::string& child = "") const { return (path_ / child).string(); }

 private:
  std::filesystem::path path_;
};

// Writes text to a file, creating its folders.
void write_text(const std::filesystem::path& path, const std::string& text);
std::string read_text(const std::filesystem::path& path);

// Runs the built xyolo binary with arguments (a shell command line), capturing stdout+stderr.
struct CommandResult {
  int exit_code = 0;
  std::string output;
};
CommandResult run_xyolo(const std::string& arguments, const std::string& working_dir = "");
CommandResult run_shell(const std::string& command);

// `xyolo synth -n images --seed seed` into dir/synth, converted with --resize 256x256 into
// dir/data (network-sized images); returns dir/data, or "" after adding a failure.
std::string synthetic_dataset(const TempDir& dir, int images, int seed);

std::string source_dir();

// The what() of the exception of type E that `action` throws, or "no error".
template <typename E, typename Action>
std::string message_of(Action action) {
  try {
    action();
  } catch (const E& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace xyolo::testing
