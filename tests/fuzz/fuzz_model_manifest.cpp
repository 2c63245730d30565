// A model folder's model.json, resolved as every command that takes MODEL resolves it (schema,
// file names, the weights' sha256) beside a real model.cfg and model.weights. model_files.h
// promises std::runtime_error naming the manifest.
#include <stdexcept>

#include "fuzz_support.h"
#include "model_files.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool files_written = [] {
    fuzz::write_scratch("model/model.cfg", "[net]\nwidth=8\nheight=8\nchannels=3\n");
    fuzz::write_scratch("model/model.weights", std::string(20, '\0'));
    return true;
  }();
  (void)files_written;
  const std::string path = fuzz::write_scratch("model/model.json", data, size);
  try {
    apps::ModelOptions options;
    options.model = fuzz::scratch_dir() + "/model";
    apps::resolve_model(options);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
