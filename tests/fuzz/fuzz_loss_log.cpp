// A training log (loss.csv, or either Darknet's output), read and judged as `xyolo loss-check`
// does. Its header promises std::runtime_error for a log with no loss lines; judge() promises
// std::invalid_argument for too few points to fit.
#include <stdexcept>

#include "xyolo/train/loss_curve.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const train::LossCurve curve = train::parse_loss_curve(text, "fuzz.log");
    if (curve.iteration.size() <= 2000) train::judge(curve, 600, 100, train::Criteria{});
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
