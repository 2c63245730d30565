// A Darknet cfg, parsed and planned as a Network (within 256 MiB: a larger plan is refused, which
// is what the memory check is for), then described layer by layer as `xyolo info` does.
#include "fuzz_support.h"
#include "xyolo/infer/error.h"
#include "xyolo/infer/network.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const infer::Network net =
        infer::Network::from_cfg(infer::parse_cfg(text, "fuzz.cfg"), size_t(256) << 20);
    double ops = 0;
    for (const auto& layer : net.layers())
      ops += layer->float_ops() + layer->binary_ops() + double(layer->summary().size());
    volatile double sink = ops;  // so that the loop is not optimised away
    (void)sink;
  } catch (const infer::ModelError&) {
  }
  return 0;
}
