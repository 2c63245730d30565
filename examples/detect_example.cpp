// The runtime on a robot, with nothing but libinfer: load a model, detect on an 8-bit RGB frame.
// Build:  cmake -S libinfer -B build-pi && cmake --build build-pi
//         c++ -O2 -std=c++17 examples/detect_example.cpp -Ilibinfer/include
//         build-pi/libxyolo_infer.a
// Run:    ./a.out model.cfg model.weights frame.ppm   (a binary PPM, as robot cameras dump them)
#include <cstdio>
#include <fstream>
#include <vector>

#include "xyolo/infer/detector.h"

int main(int argc, char** argv) {
  if (argc != 4)
    return std::fprintf(stderr, "usage: %s model.cfg model.weights frame.ppm\n", argv[0]), 2;
  std::ifstream ppm(argv[3], std::ios::binary);
  std::string magic;
  int width = 0, height = 0, max_value = 0;
  ppm >> magic >> width >> height >> max_value;
  ppm.get();  // the single whitespace before the pixels
  std::vector<uint8_t> rgb(size_t(width) * height * 3);
  if (magic != "P6" || max_value != 255 ||
      !ppm.read(reinterpret_cast<char*>(rgb.data()), rgb.size()))
    return std::fprintf(stderr, "%s: not an 8-bit binary PPM\n", argv[3]), 1;
  try {
    xyolo::infer::Detector detector(argv[1], argv[2]);  // throws for a bad cfg or weights file
    std::vector<xyolo::infer::Detection> boxes;          // reused from frame to frame
    // The frame loop's call never throws: a frame it cannot use gives a status. It allocates
    // nothing once `boxes` has grown, and returns at most 100 boxes, the most confident.
    const xyolo::infer::Thresholds thresholds{0.25f, 0.45f, 100};  // confidence, NMS IoU, cap
    const auto status = detector.detect({rgb.data(), width, height}, boxes, thresholds);
    if (status != xyolo::infer::DetectStatus::kOk)
      return std::fprintf(stderr, "%s\n", xyolo::infer::to_string(status)), 1;
    for (const auto& d : boxes)
      std::printf("class %d  %.2f  %.0f %.0f %.0f %.0f\n", d.cls, d.confidence, d.box.x1, d.box.y1,
                  d.box.x2, d.box.y2);
  } catch (const std::exception& e) {
    return std::fprintf(stderr, "%s\n", e.what()), 1;
  }
  return 0;
}
