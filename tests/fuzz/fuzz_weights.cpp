// A .weights file for a small fixed network (a float and an XNOR convolution, batch-norm, a
// [yolo] head), loaded and run once: a header or size the reader mis-takes shows up here.
#include <vector>

#include "fuzz_support.h"
#include "xyolo/infer/error.h"
#include "xyolo/infer/network.h"

using namespace xyolo;

namespace {

const char* kCfg = R"([net]
width=16
height=16
channels=3
[convolutional]
batch_normalize=1
filters=4
size=3
stride=1
pad=1
activation=leaky
[convolutional]
batch_normalize=1
xnor=1
filters=4
size=3
stride=2
pad=1
activation=leaky
[convolutional]
filters=18
size=1
stride=1
activation=linear
[yolo]
mask=0,1,2
anchors=2,2,4,4,8,8
classes=1
num=3
)";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static infer::Network net = infer::Network::from_cfg(infer::parse_cfg(kCfg, "fuzz.cfg"));
  const std::string path = fuzz::write_scratch("fuzz.weights", data, size);
  try {
    net.load_weights(path);
    const std::vector<float> input(3 * 16 * 16, 0.5f);
    net.forward(input.data());
  } catch (const infer::ModelError&) {
  }
  return 0;
}
