#include "xyolo/infer/detector.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>

#include "xyolo/infer/error.h"

namespace xyolo::infer {

float iou(const Box& a, const Box& b) {
  const float area_a = (a.x2 - a.x1) * (a.y2 - a.y1), area_b = (b.x2 - b.x1) * (b.y2 - b.y1);
  if (!(area_a > 0) || !(area_b > 0)) return 0;
  const float w = std::min(a.x2, b.x2) - std::max(a.x1, b.x1),
              h = std::min(a.y2, b.y2) - std::max(a.y1, b.y1);
  if (w <= 0 || h <= 0) return 0;
  const float inter = w * h;
  return inter / (area_a + area_b - inter);
}

float* Candidates::add(const Box& box, float objectness_value) {
  boxes.push_back(box);
  objectness.push_back(objectness_value);
  probabilities.resize(probabilities.size() + size_t(classes), 0.f);
  return probabilities_of(size() - 1);
}

void Candidates::clear() {
  boxes.clear();
  objectness.clear();
  probabilities.clear();
}

void Candidates::reserve(size_t candidates) {
  boxes.reserve(candidates);
  objectness.reserve(candidates);
  probabilities.reserve(candidates * size_t(classes));
  workspace.order.reserve(candidates);
  for (auto* kept : {&workspace.x1, &workspace.y1, &workspace.x2, &workspace.y2, &workspace.area})
    kept->reserve(candidates);
}

void decode_yolo(const YoloLayer& l, const float* out, int net_w, int net_h, float threshold,
                 Candidates& candidates) {
  if (candidates.size() == 0) candidates.classes = l.classes;
  if (candidates.classes != l.classes)
    throw std::invalid_argument("decode_yolo: [yolo] layers with different class counts");
  const int lw = l.out_shape.w, lh = l.out_shape.h, spatial = lw * lh;
  for (int p = 0; p < spatial; ++p) {
    const int i = p % lw, j = p / lw;
    for (size_t n = 0; n < l.mask.size(); ++n) {
      const float* base = out + n * (l.classes + 5) * spatial + p;
      const float objectness = base[4 * spatial];
      if (objectness <= threshold) continue;
      const auto entry = [&](int k) { return objectness * base[(5 + k) * spatial]; };
      int k = 0;
      while (k < l.classes && !(entry(k) > threshold)) ++k;
      if (k == l.classes) continue;  // no class entry would survive: skip the box maths
      const float cx = (i + base[0]) / lw, cy = (j + base[spatial]) / lh;
      const float w = std::exp(base[2 * spatial]) * l.anchors[2 * l.mask[n]] / net_w;
      const float h = std::exp(base[3 * spatial]) * l.anchors[2 * l.mask[n] + 1] / net_h;
      float* probabilities =
          candidates.add({cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2}, objectness);
      for (; k < l.classes; ++k) probabilities[k] = entry(k) > threshold ? entry(k) : 0;
    }
  }
}

namespace {

// IoU above `nms` with any of the n kept boxes: iou() for every pair, written without branches
// so that it vectorises (16 pairs an instruction with AVX-512). It replaced a loop that rejected
// disjoint pairs by their extents first: with every anchor a candidate and no cap, NMS took 51%
// of the frame that way. detector.cpp is built with -ffp-contract=off, so that both compute the
// same rounding.
#if defined(__x86_64__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
bool overlaps_any(const Box& a, const float* __restrict x1, const float* __restrict y1,
                  const float* __restrict x2, const float* __restrict y2,
                  const float* __restrict area, size_t n, float nms) {
  const float area_a = (a.x2 - a.x1) * (a.y2 - a.y1);
  if (!(area_a > 0)) return false;
  int overlaps = 0;
  for (size_t j = 0; j < n; ++j) {
    const float w = std::min(a.x2, x2[j]) - std::max(a.x1, x1[j]),
                h = std::min(a.y2, y2[j]) - std::max(a.y1, y1[j]);
    const float inter = w * h;
    overlaps += (area[j] > 0) & (w > 0) & (h > 0) & (inter / (area_a + area[j] - inter) > nms);
  }
  return overlaps > 0;
}

}  // namespace

void nms_per_class(Candidates& c, float nms, int max_per_class) {
  // Darknet's do_nms_sort compares every pair after each better box that survives. The same
  // result, a box survives when no better surviving box overlaps it, comes from comparing each box
  // with the kept ones only. Candidates with probability 0 for a class cannot suppress or be
  // suppressed in it, so only the others are sorted.
  const size_t classes = size_t(c.classes);
  Candidates::Workspace& kept = c.workspace;
  for (size_t k = 0; k < classes; ++k) {
    const auto probability = [&](uint32_t i) -> float& { return c.probabilities[i * classes + k]; };
    kept.order.clear();
    for (uint32_t i = 0; i < c.size(); ++i)
      if (probability(i) > 0) kept.order.push_back(i);
    // Darknet's stable sort, by probability with ties in candidate order, without its buffer.
    std::sort(kept.order.begin(), kept.order.end(), [&](uint32_t a, uint32_t b) {
      return probability(a) > probability(b) || (probability(a) == probability(b) && a < b);
    });
    for (auto* v : {&kept.x1, &kept.y1, &kept.x2, &kept.y2, &kept.area}) v->clear();
    for (const uint32_t i : kept.order) {
      const Box& b = c.boxes[i];
      const bool full = max_per_class > 0 && kept.x1.size() >= size_t(max_per_class);
      if (full ||
          (nms < 1 && overlaps_any(b, kept.x1.data(), kept.y1.data(), kept.x2.data(),
                                   kept.y2.data(), kept.area.data(), kept.x1.size(), nms))) {
        probability(i) = 0;
        continue;
      }
      kept.x1.push_back(b.x1), kept.y1.push_back(b.y1), kept.x2.push_back(b.x2);
      kept.y2.push_back(b.y2), kept.area.push_back((b.x2 - b.x1) * (b.y2 - b.y1));
    }
  }
}

void append_detections(const Candidates& candidates, float threshold, int width, int height,
                       int net_w, int net_h, bool letterbox, std::vector<Detection>& detections) {
  // Letterbox: the image was scaled by s into the middle of the network input (correct_yolo_boxes).
  float sx = 1, sy = 1, ox = 0, oy = 0;
  if (letterbox) {
    const float s = std::min(float(net_w) / width, float(net_h) / height);
    sx = float(net_w) / (width * s), sy = float(net_h) / (height * s);
    ox = (net_w - width * s) / 2 / net_w, oy = (net_h - height * s) / 2 / net_h;
  }
  for (size_t i = 0; i < candidates.size(); ++i) {
    const Box& b = candidates.boxes[i];
    const float* probabilities = candidates.probabilities_of(i);
    for (int k = 0; k < candidates.classes; ++k) {
      if (!(probabilities[k] > threshold)) continue;
      Detection d;
      d.cls = k;
      d.confidence = probabilities[k];
      d.box = {(b.x1 - ox) * sx * width, (b.y1 - oy) * sy * height, (b.x2 - ox) * sx * width,
               (b.y2 - oy) * sy * height};
      detections.push_back(d);
    }
  }
}

std::vector<Detection> to_detections(const Candidates& candidates, float threshold, int width,
                                     int height, int net_w, int net_h, bool letterbox) {
  std::vector<Detection> detections;
  append_detections(candidates, threshold, width, height, net_w, net_h, letterbox, detections);
  return detections;
}

void keep_most_confident(std::vector<Detection>& detections, int max_detections) {
  if (max_detections <= 0 || detections.size() <= size_t(max_detections)) return;
  // A total order, so that equal confidences are cut the same way on every platform; the heap of
  // partial_sort allocates nothing.
  const auto more_confident = [](const Detection& a, const Detection& b) {
    if (a.confidence != b.confidence) return a.confidence > b.confidence;
    if (a.cls != b.cls) return a.cls < b.cls;
    if (a.box.y1 != b.box.y1) return a.box.y1 < b.box.y1;
    return a.box.x1 < b.box.x1;
  };
  std::partial_sort(detections.begin(), detections.begin() + max_detections, detections.end(),
                    more_confident);
  detections.resize(size_t(max_detections));
}

namespace {

// Interleaved 8-bit RGB to three float planes in [0, 1]. __restrict because uint8_t may alias float
// (without it nothing is vectorised); the AVX2 clone deinterleaves 2x faster than SSE2.
#if defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
void rgb_to_planes(const uint8_t* __restrict rgb, size_t plane, float* __restrict input) {
  float* __restrict r = input;
  float* __restrict g = input + plane;
  float* __restrict b = input + 2 * plane;
  for (size_t p = 0; p < plane; ++p) {
    r[p] = rgb[3 * p] * (1.f / 255.f);
    g[p] = rgb[3 * p + 1] * (1.f / 255.f);
    b[p] = rgb[3 * p + 2] * (1.f / 255.f);
  }
}

// prepare_input for any frame: `channels` bytes a pixel (the first three RGB), rows `stride` apart.
void prepare_frame(const uint8_t* pixels, int width, int height, int channels, size_t stride,
                   int net_w, int net_h, bool letterbox, float* input) {
  int new_w = net_w, new_h = net_h;
  if (letterbox) {
    const float s = std::min(float(net_w) / width, float(net_h) / height);
    new_w = int(width * s), new_h = int(height * s);
    std::fill(input, input + size_t(3) * net_w * net_h, .5f);
  }
  const size_t plane = size_t(net_w) * net_h;
  if (new_w == width && new_h == height && !letterbox && channels == 3 &&
      stride == size_t(width) * 3) {  // network-sized and packed: a conversion, no resampling
    rgb_to_planes(pixels, plane, input);
    return;
  }
  const int dx = (net_w - new_w) / 2, dy = (net_h - new_h) / 2;
  const float scale_x = float(width) / new_w, scale_y = float(height) / new_h;
  for (int y = 0; y < new_h; ++y) {
    const float fy = std::clamp((y + .5f) * scale_y - .5f, 0.f, float(height - 1));
    const int y0 = int(fy), y1 = std::min(y0 + 1, height - 1);
    const float wy = fy - y0;
    for (int x = 0; x < new_w; ++x) {
      const float fx = std::clamp((x + .5f) * scale_x - .5f, 0.f, float(width - 1));
      const int x0 = int(fx), x1 = std::min(x0 + 1, width - 1);
      const float wx = fx - x0;
      for (int c = 0; c < 3; ++c) {
        const auto at = [&](int yy, int xx) {
          return float(pixels[size_t(yy) * stride + size_t(xx) * channels + c]);
        };
        const float top = at(y0, x0) * (1 - wx) + at(y0, x1) * wx,
                    bottom = at(y1, x0) * (1 - wx) + at(y1, x1) * wx;
        input[c * plane + size_t(y + dy) * net_w + (x + dx)] =
            (top * (1 - wy) + bottom * wy) / 255.f;
      }
    }
  }
}

DetectStatus check_frame(const Frame& f) {
  if (!f.pixels) return DetectStatus::kNoPixels;
  if (f.channels != 3 && f.channels != 4) return DetectStatus::kUnsupportedChannels;
  constexpr int kLargest = 32768;
  if (f.width < 1 || f.height < 1 || f.width > kLargest || f.height > kLargest)
    return DetectStatus::kBadSize;
  if (f.stride != 0 && f.stride < size_t(f.width) * size_t(f.channels))
    return DetectStatus::kBadSize;
  return DetectStatus::kOk;
}

}  // namespace

void prepare_input(const uint8_t* rgb, int width, int height, int net_w, int net_h, bool letterbox,
                   float* input) {
  prepare_frame(rgb, width, height, 3, size_t(width) * 3, net_w, net_h, letterbox, input);
}

const char* to_string(DetectStatus status) {
  switch (status) {
    case DetectStatus::kOk:
      return "ok";
    case DetectStatus::kNoPixels:
      return "the frame has no pixels (null pointer)";
    case DetectStatus::kBadSize:
      return "the frame's width, height or stride is impossible";
    case DetectStatus::kUnsupportedChannels:
      return "the frame is neither RGB (3 channels) nor RGBA (4)";
    default:
      return "out of memory";
  }
}

Detector::Detector(const std::string& cfg_path, const std::string& weights_path)
    : Detector(Network::from_cfg_file(cfg_path)) {
  network_.load_weights(weights_path);
}

Detector::Detector(Network network) : network_(std::move(network)) {
  input_.resize(network_.input_shape().size());
  size_t most_candidates = 0;
  for (size_t i = 0; i < network_.layers().size(); ++i)
    if (auto* y = dynamic_cast<const YoloLayer*>(network_.layers()[i].get())) {
      if (!yolo_layers_.empty() && y->classes != classes())
        throw ModelError(network_.cfg_file(), 0,
                         "the [yolo] layers disagree on the number of classes");
      yolo_layers_.push_back(i);
      most_candidates += size_t(y->out_shape.w) * y->out_shape.h * y->mask.size();
    }
  if (yolo_layers_.empty())
    throw ModelError(network_.cfg_file(), 0, "the network has no [yolo] layer: nothing to detect");
  candidates_.classes = classes();
  candidates_.reserve(most_candidates);
}

int Detector::classes() const {
  if (yolo_layers_.empty()) return 0;
  return static_cast<const YoloLayer&>(*network_.layers()[yolo_layers_[0]]).classes;
}

DetectStatus Detector::detect(const Frame& frame, std::vector<Detection>& out,
                              const Thresholds& t) noexcept {
  out.clear();
  const DetectStatus status = check_frame(frame);
  if (status != DetectStatus::kOk) return status;
  try {
    const NetOptions& o = network_.options();
    const size_t stride = frame.stride ? frame.stride : size_t(frame.width) * frame.channels;
    prepare_frame(frame.pixels, frame.width, frame.height, frame.channels, stride, o.width,
                  o.height, o.letter_box, input_.data());
    run_network(input_.data(), t);
    const NetOptions& net = network_.options();
    append_detections(candidates_, t.confidence, frame.width, frame.height, net.width, net.height,
                      net.letter_box, out);
    keep_most_confident(out, t.max_detections);
  } catch (const std::bad_alloc&) {
    out.clear();
    return DetectStatus::kOutOfMemory;
  }
  return DetectStatus::kOk;
}

std::vector<Detection> Detector::detect(const uint8_t* rgb, int width, int height,
                                        const Thresholds& t) {
  std::vector<Detection> out;
  const DetectStatus status = detect(Frame{rgb, width, height, 3, 0}, out, t);
  if (status != DetectStatus::kOk) throw std::invalid_argument(to_string(status));
  return out;
}

void Detector::run_network(const float* input, const Thresholds& t) {
  const NetOptions& o = network_.options();
  network_.forward(input);
  candidates_.clear();
  for (const size_t i : yolo_layers_)
    decode_yolo(static_cast<const YoloLayer&>(*network_.layers()[i]), network_.output(i), o.width,
                o.height, t.confidence, candidates_);
  if (t.nms < 1 || t.max_detections > 0) nms_per_class(candidates_, t.nms, t.max_detections);
}

std::vector<Detection> Detector::detect_input(const float* input, int width, int height,
                                              const Thresholds& t) {
  run_network(input, t);
  const NetOptions& o = network_.options();
  std::vector<Detection> detections =
      to_detections(candidates_, t.confidence, width, height, o.width, o.height, o.letter_box);
  keep_most_confident(detections, t.max_detections);
  return detections;
}

}  // namespace xyolo::infer
