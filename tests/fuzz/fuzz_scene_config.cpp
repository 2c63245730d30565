// The mesh scenes' SCENE.yaml, read as `xyolo synth --scene` reads it.
#include <stdexcept>

#include "xyolo/dataset/error.h"
#include "xyolo/dataset/scene.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    dataset::parse_scene_config(text, "fuzz.yaml");
  } catch (const dataset::InputError&) {
  } catch (const std::invalid_argument&) {  // a value out of range: validate()'s one line
  }
  return 0;
}
