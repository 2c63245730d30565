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
  // At most this many detections a frame, the most confident (0: no cap). It bounds the time an
  // unsure model takes: with random weights every anchor passes .25. eval and `detect --nms 1`
  // turn it off; the cap drops only what Darknet's NMS would rank below the first
  // max_detections.
  int max_detections = 100;
};

// The candidate boxes of a frame's [yolo] layers (Darknet's `detection`s), as arrays: box i has
// boxes[i] (normalised to the network input, [0, 1]), objectness[i] and the class entries
// probabilities[i * classes + k] (objectness x class probability, 0 at or below the threshold).
// clear() keeps the capacity, so a Detector decodes frame after frame without allocating.
struct Candidates {
  int classes = 0;
  std::vector<Box> boxes;
  std::vector<float> objectness;
  std::vector<float> probabilities;

  explicit Candidates(int classes = 0) : classes(classes) {}
  size_t size() const { return boxes.size(); }
  float* probabilities_of(size_t i) { return probabilities.data() + i * size_t(classes); }
  const float* probabilities_of(size_t i) const {
    return probabilities.data() + i * size_t(classes);
  }
  // Appends a candidate with all class entries 0 and returns them.
  float* add(const Box& box, float objectness_value);
  void clear();
  void reserve(size_t candidates);

  // nms_per_class's workspace, kept here so that it is allocated once: a class's candidates by
  // probability, and the boxes kept so far as arrays (so that comparing with them vectorises).
  struct Workspace {
    std::vector<uint32_t> order;
    std::vector<float> x1, y1, x2, y2, area;
  } workspace;
};

// Darknet's get_yolo_detections for one [yolo] layer output: x = (i + sx) / lw,
// w = exp(tw) * anchor_w / net_w, candidates with objectness > threshold. Appends, cell by cell
// and anchor by anchor, only the candidates with a class entry above the threshold (the others
// could never become a detection); the box maths runs after that test.
void decode_yolo(const YoloLayer& layer, const float* output, int net_width, int net_height,
                 float threshold, Candidates& candidates);

// Darknet's do_nms_sort: per class, by probability, zero the probability of boxes overlapping a
// better one by more than `nms`. With `max_per_class` > 0, each class stops after that many
// boxes are kept and zeroes the rest: the kept ones are the first max_per_class that Darknet
// keeps, and the work is bounded by candidates x max_per_class.
void nms_per_class(Candidates& candidates, float nms, int max_per_class = 0);

// One detection per class entry above `threshold`, boxes scaled to an image of width x height
// (the network saw it stretched, or letterboxed when `letterbox`). append_detections adds them
// to `detections` instead.
void append_detections(const Candidates& candidates, float threshold, int width, int height,
                       int net_width, int net_height, bool letterbox,
                       std::vector<Detection>& detections);
std::vector<Detection> to_detections(const Candidates& candidates, float threshold, int width,
                                     int height, int net_width, int net_height, bool letterbox);

// Keeps the `max_detections` most confident (0: all), most confident first. Without a cut the
// order is left as it is.
void keep_most_confident(std::vector<Detection>& detections, int max_detections);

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
  // `out` is cleared and refilled, so its capacity is reused from frame to frame. Once `out` has
  // grown to what a frame needs (before the max_detections cut, at most classes x
  // max_detections), nothing is allocated per frame (tests/libinfer/test_detector).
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
  std::vector<size_t> yolo_layers_;
  std::vector<float> input_;
  Candidates candidates_;  // reserved for every anchor of every cell: no allocation per frame
};

}  // namespace xyolo::infer
