// The runtime's public API for a robot's vision code.
//
//   xyolo::infer::Detector detector("model.cfg", "model.weights");
//   for (const auto& d : detector.detect(rgb, width, height))  // 8-bit RGB, row-major
//     printf("%d %.2f %.0f %.0f %.0f %.0f\n", d.cls, d.confidence, d.box.x1, d.box.y1, d.box.x2,
//     d.box.y2);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xyolo/infer/network.h"

namespace xyolo::infer {

// Corners in pixels (x1 <= x2, y1 <= y2).
struct Box {
  float x1 = 0, y1 = 0, x2 = 0, y2 = 0;
};

// Intersection over union; 0 when either box has no area (Darknet's box_iou has no such guard).
float iou(const Box& a, const Box& b);

struct Detection {
  int cls = 0;
  float confidence = 0;  // objectness x class probability
  Box box;
};

struct Thresholds {
  float confidence = .25f;  // keep class entries with objectness x probability above this
  float nms = .45f;         // per-class NMS IoU; 1 keeps every box
};

// A candidate box of a YOLO layer with its per-class probabilities (Darknet's `detection`).
struct Candidate {
  Box box;  // normalised to the network input, [0, 1]
  float objectness = 0;
  std::vector<float> probabilities;  // objectness x class probability, 0 at or below the threshold
};

// Darknet's get_yolo_detections for one [yolo] layer output: x = (i + sx) / lw,
// w = exp(tw) * anchor_w / net_w, candidates with objectness > threshold.
void decode_yolo(const YoloLayer& layer, const float* output, int net_width, int net_height,
                 float threshold, std::vector<Candidate>& candidates);

// Darknet's do_nms_sort: per class, by probability, zero the probability of boxes overlapping a
// better one by more than `nms`.
void nms_per_class(std::vector<Candidate>& candidates, int classes, float nms);

// One detection per class entry above `threshold`, boxes scaled to an image of width x height
// (the network saw it stretched, or letterboxed when `letterbox`). append_detections adds them
// to `detections` instead.
void append_detections(const std::vector<Candidate>& candidates, float threshold, int width,
                       int height, int net_width, int net_height, bool letterbox,
                       std::vector<Detection>& detections);
std::vector<Detection> to_detections(const std::vector<Candidate>& candidates, float threshold,
                                     int width, int height, int net_width, int net_height,
                                     bool letterbox);

// Resizes interleaved 8-bit RGB to the network input (3 planes of floats in [0, 1]): bilinear with
// OpenCV's INTER_LINEAR pixel-centre convention (what training uses), stretched, or letterboxed on
// grey 0.5 as Darknet's letterbox_image.
void prepare_input(const uint8_t* rgb, int width, int height, int net_width, int net_height,
                   bool letterbox, float* input);

// A camera frame as a robot's vision code has it: 8-bit interleaved pixels, rows `stride` bytes
// apart (0: packed, width x channels).
struct Frame {
  const uint8_t* pixels = nullptr;
  int width = 0, height = 0;
  int channels = 3;  // 3: RGB; 4: RGBA, the alpha ignored
  size_t stride = 0;
};

enum class DetectStatus {
  kOk,
  kNoPixels,             // pixels is null
  kBadSize,              // width or height below 1 or above 32768, or stride < width x channels
  kUnsupportedChannels,  // channels other than 3 or 4 (a grey or BGR565 frame, say)
  kOutOfMemory,
};
const char* to_string(DetectStatus status);

class Detector {
 public:
  Detector(const std::string& cfg_path, const std::string& weights_path);
  explicit Detector(Network network);
  // The robot's form: never throws. A frame it cannot use gives its status and no detections;
  // `out` is cleared and refilled, so its capacity is reused from frame to frame.
  //   std::vector<Detection> boxes;
  //   if (detector.detect({rgb, 640, 480}, boxes) != DetectStatus::kOk) ...
  DetectStatus detect(const Frame& frame, std::vector<Detection>& out,
                      const Thresholds& thresholds = {}) noexcept;
  // Packed RGB; throws std::invalid_argument for a frame detect(Frame) would refuse.
  std::vector<Detection> detect(const uint8_t* rgb, int width, int height,
                                const Thresholds& thresholds = {});
  // Runs an already prepared network-sized input (3 x H x W floats).
  std::vector<Detection> detect_input(const float* input, int width, int height,
                                      const Thresholds& thresholds);
  Network& network() { return network_; }
  int classes() const;

 private:
  // input (the network's size) -> candidates_, after NMS
  void run_network(const float* input, const Thresholds& thresholds);
  Network network_;
  std::vector<float> input_;
  std::vector<Candidate> candidates_;
};

}  // namespace xyolo::infer
