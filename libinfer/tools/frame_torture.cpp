// Detector::detect(Frame) on random frames: random sizes (0 and negative included), channel counts,
// strides (short ones included), null pixels, contents and thresholds, each frame in a buffer of
// exactly its bytes so that AddressSanitizer sees any read past it. Every frame must give the
// status its shape calls for, and every box must be finite. Built with nothing but libinfer, so
// that scripts/asan_frames.sh can build it under ASan and UBSan. Usage: xyolo_frame_torture
// [frames] [seed]   (exit 0: every frame as expected)
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "xyolo/infer/detector.h"

using namespace xyolo::infer;

namespace {

// A small network with every layer type the runtime has, XNOR included, at 16x16 (160 candidate
// boxes) so that a frame costs little next to its preparation.
Network small_network(std::mt19937& rng) {
  Network net = Network::from_cfg(parse_cfg(
      "[net]\nwidth=16\nheight=16\nchannels=3\n"
      "[convolutional]\nbatch_normalize=1\nfilters=4\nsize=3\npad=1\nactivation=leaky\n"
      "[maxpool]\nsize=2\nstride=2\n"
      "[convolutional]\nbatch_normalize=1\nxnor=1\nfilters=8\nsize=3\npad=1\nactivation=leaky\n"
      "[convolutional]\nfilters=14\nsize=1\nactivation=linear\n"
      "[yolo]\nmask=0,1\nanchors=4,6, 12,10\nclasses=2\nnum=2\n"
      "[route]\nlayers=-3\n"
      "[upsample]\nstride=2\n"
      "[convolutional]\nfilters=14\nsize=1\nactivation=linear\n"
      "[yolo]\nmask=0,1\nanchors=4,6, 12,10\nclasses=2\nnum=2\n",
      "torture.cfg"));
  std::uniform_real_distribution<float> weight(-1, 1), positive(.5f, 2);
  for (auto& layer : net.layers())
    if (auto* conv = dynamic_cast<ConvolutionalLayer*>(layer.get())) {
      for (float& w : conv->weights) w = weight(rng);
      for (float& b : conv->biases) b = weight(rng) * .1f;
      for (float& v : conv->rolling_variance) v = positive(rng);
      conv->prepare();
    }
  return net;
}

DetectStatus expected_status(const Frame& f) {
  if (!f.pixels) return DetectStatus::kNoPixels;
  if (f.channels != 3 && f.channels != 4) return DetectStatus::kUnsupportedChannels;
  if (f.width < 1 || f.height < 1 || f.width > 32768 || f.height > 32768)
    return DetectStatus::kBadSize;
  if (f.stride != 0 && f.stride < size_t(f.width) * size_t(f.channels))
    return DetectStatus::kBadSize;
  return DetectStatus::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  const long frames = argc > 1 ? std::atol(argv[1]) : 100000;
  std::mt19937 rng(argc > 2 ? unsigned(std::atoi(argv[2])) : 1u);
  Detector detector(small_network(rng));
  std::vector<Detection> out;
  long ok = 0, refused = 0, boxes = 0;
  for (long i = 0; i < frames; ++i) {
    Frame f;
    const bool large = rng() % 128 == 0;
    f.width = int(rng() % (large ? 800 : 64)) - (rng() % 16 == 0 ? 8 : 0);
    f.height = int(rng() % (large ? 800 : 64)) - (rng() % 16 == 0 ? 8 : 0);
    f.channels = rng() % 8 == 0 ? int(rng() % 6) : (rng() % 2 ? 3 : 4);
    const size_t row = size_t(std::max(f.width, 0)) * size_t(std::max(f.channels, 0));
    const bool short_rows = rng() % 8 == 0 && row >= 3;
    f.stride = rng() % 4 == 0 ? 0 : short_rows ? row - 1 - rng() % 2 : row + rng() % 9;
    const size_t bytes = (f.stride ? f.stride : row) * size_t(std::max(f.height, 0));
    std::vector<uint8_t> pixels(bytes);
    uint64_t noise = rng() | 1;  // xorshift: 8 bytes a step, fast enough under ASan
    for (size_t k = 0; k < bytes; ++k) {
      if (k % 8 == 0) noise ^= noise << 13, noise ^= noise >> 7, noise ^= noise << 17;
      pixels[k] = uint8_t(noise >> (8 * (k % 8)));
    }
    f.pixels = rng() % 32 == 0 ? nullptr : pixels.data();
    if (bytes == 0 && f.pixels) f.pixels = reinterpret_cast<const uint8_t*>("");  // not null
    // Now and then a threshold of 0: every candidate passes, the decoding's worst case.
    const float confidence = rng() % 16 == 0 ? 0.f : .05f + float(rng() % 950) / 1000.f;
    const Thresholds t{confidence, float(rng() % 1001) / 1000.f,
                       rng() % 4 == 0 ? 0 : int(rng() % 200)};
    const DetectStatus status = detector.detect(f, out, t);
    if (status != expected_status(f)) {
      std::fprintf(stderr, "frame %ld (%dx%d, %d channels, stride %zu): %s, expected %s\n", i,
                   f.width, f.height, f.channels, f.stride, to_string(status),
                   to_string(expected_status(f)));
      return 1;
    }
    for (const Detection& d : out)
      if (!std::isfinite(d.box.x1) || !std::isfinite(d.box.y2) || !(d.confidence > t.confidence)) {
        std::fprintf(stderr, "frame %ld: a box that is not finite or under the threshold\n", i);
        return 1;
      }
    (status == DetectStatus::kOk ? ok : refused) += 1;
    boxes += long(out.size());
  }
  std::printf("%ld frames: %ld detected (%ld boxes), %ld refused with their status\n", frames, ok,
              boxes, refused);
  return 0;
}
