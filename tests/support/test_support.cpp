#include "test_support.h"

#include <unistd.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;

namespace xyolo::testing {

std::string shared_data(const std::string& relative) {
  const fs::path path = fs::path(XYOLO_SHARED_DATA) / relative;
  return fs::exists(path) ? path.string() : "";
}

TempDir::TempDir(const std::string& tag) {
  std::random_device device;
  path_ = fs::temp_directory_path() /
          (tag + "-" + std::to_string(getpid()) + "-" + std::to_string(device()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

void write_text(const fs::path& path, const std::string& text) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

CommandResult run_shell(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

CommandResult run_xyolo(const std::string& arguments, const std::string& working_dir) {
  std::string command = std::string("'") + XYOLO_BINARY + "' " + arguments;
  if (!working_dir.empty()) command = "cd '" + working_dir + "' && " + command;
  return run_shell(command);
}

std::string synthetic_dataset(const TempDir& dir, int images, int seed) {
  const CommandResult synth = run_xyolo("synth -n " + std::to_string(images) + " --seed " +
                                        std::to_string(seed) + " --quiet -o " + dir.str("synth"));
  if (synth.exit_code != 0) {
    ADD_FAILURE() << "xyolo synth: " << synth.output;
    return "";
  }
  const CommandResult converted =
      run_xyolo("convert " + dir.str("synth/annotations.yaml") + " --images " +
                dir.str("synth/images") + " -o " + dir.str("data") + " --resize 256x256 --quiet");
  if (converted.exit_code != 0) {
    ADD_FAILURE() << "xyolo convert: " << converted.output;
    return "";
  }
  return dir.str("data");
}

std::string source_dir() {
  return XYOLO_SOURCE_DIR;
}

}  // namespace xyolo::testing
