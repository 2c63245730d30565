// The sweep's space file (YAML), read as `xyolo sweep --space` reads it, and every trial's cfg
// made from it.
#include "xyolo/dataset/error.h"
#include "xyolo/train/sweep.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const train::SweepSpace space = train::parse_sweep_space(text, "fuzz.yaml");
    const std::vector<train::Trial> trials = train::sample_trials(space);
    for (size_t k = 0; k < trials.size() && k < 4; ++k) train::trial_setup(space, trials[k], 2);
  } catch (const dataset::InputError&) {
  }
  return 0;
}
