// The augmentation config (YAML), read as `xyolo augment --config` and `xyolo train --augment`
// read it.
#include "xyolo/dataset/augment.h"
#include "xyolo/dataset/error.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    dataset::parse_augment_config(text, "fuzz.yaml");
  } catch (const dataset::InputError&) {
  }
  return 0;
}
