// The layers of a Darknet network, one small class per [section] type. A layer is parsed from its
// cfg section, planned (output shape from input shapes), loaded (weights), then run forward.
// Tensors are float, channel-major (C x H x W), one image at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "xyolo/infer/cfg.h"

namespace xyolo::infer {

struct Shape {
  int c = 0, h = 0, w = 0;
  size_t size() const { return size_t(c) * size_t(h) * size_t(w); }
  bool operator==(const Shape& o) const { return c == o.c && h == o.h && w == o.w; }
};

class WeightsReader;
class WeightsWriter;

class Layer {
 public:
  virtual ~Layer() = default;
  virtual const char* type() const = 0;
  // Sets out_shape from the shapes of the sources, and what parameter_count() will be; allocates
  // nothing (the network checks the memory first). Throws ModelError naming the cfg line.
  virtual void plan(const std::vector<Shape>& inputs) = 0;
  // Allocates the parameters that plan() counted.
  virtual void allocate() {}
  virtual void load(WeightsReader&) {}
  virtual void save(WeightsWriter&) const {}
  // in[k] is the output of sources[k]; out holds out_shape.size() floats.
  virtual void forward(const std::vector<const float*>& in, float* out) const = 0;
  virtual size_t parameter_count() const { return 0; }
  virtual double float_ops() const { return 0; }   // 2 x multiply-adds, as Darknet counts FLOPs
  virtual double binary_ops() const { return 0; }  // XNOR + popcount "multiply-adds" x 2
  virtual std::string summary() const = 0;         // "conv 16 3x3/1" for the layer table

  std::vector<int> sources;  // producing layers, -1 for the network input
  std::vector<Shape> in_shapes;
  Shape out_shape;
  int cfg_line = 0;
  std::string cfg_file;
};

enum class Activation { kLinear, kLeaky, kLogistic };

// A 2-D convolution with optional batch-norm, as Darknet's [convolutional]: padding = size/2 when
// pad=1, activation defaults to logistic. With xnor=1 the input is binarised (x > 0 ? 1 : -1), the
// weights replaced by sign(w) * mean|w| per filter, and padded taps contribute 0, as Darknet's
// training computes it (not AlexeyAB's bit-packed inference, which pads with -1).
class ConvolutionalLayer : public Layer {
 public:
  explicit ConvolutionalLayer(const CfgSection& section);
  const char* type() const override { return "convolutional"; }
  void plan(const std::vector<Shape>& inputs) override;
  void allocate() override;
  void load(WeightsReader& reader) override;
  void save(WeightsWriter& writer) const override;
  void forward(const std::vector<const float*>& in, float* out) const override;
  size_t parameter_count() const override;
  double float_ops() const override;
  double binary_ops() const override;
  std::string summary() const override;

  int filters = 1, size = 1, stride = 1, padding = 0;
  bool batch_normalize = false, xnor = false;
  Activation activation = Activation::kLogistic;
  // Parameters as the .weights file stores them.
  std::vector<float> biases, scales, rolling_mean, rolling_variance,
      weights;  // weights: [n][c][k][k]

  // Derived at load: y = conv(x) * scale + shift per filter (batch-norm and, for XNOR, mean|w|
  // folded in).
  void prepare();
  std::vector<float> fused_scale, fused_shift;
  std::vector<uint64_t> sign_bits;  // XNOR: [n][k][k][words], bit set where w > 0
  std::vector<float> filter_major;  // float, 16+ filters: pack_filter_major's (a 2nd copy)
  int words = 0;                    // 64-bit words per channel vector
  int in_channels = 0;              // of the input, set by plan()

 private:
  mutable std::vector<float> scratch_;    // im2col columns or the padded input, reused across calls
  mutable std::vector<uint64_t> packed_;  // XNOR: the input's sign bits, reused across calls
};

// Darknet's [maxpool]: stride defaults to 1, size to stride, padding to size - 1; windows start at
// -padding/2 (truncated), so padding sits on the right and bottom; taps outside are -inf.
class MaxpoolLayer : public Layer {
 public:
  explicit MaxpoolLayer(const CfgSection& section);
  const char* type() const override { return "maxpool"; }
  void plan(const std::vector<Shape>& inputs) override;
  void forward(const std::vector<const float*>& in, float* out) const override;
  std::string summary() const override;
  int size = 1, stride = 1, padding = 0;
};

// Nearest-neighbour upsampling by `stride`, times `scale`.
class UpsampleLayer : public Layer {
 public:
  explicit UpsampleLayer(const CfgSection& section);
  const char* type() const override { return "upsample"; }
  void plan(const std::vector<Shape>& inputs) override;
  void forward(const std::vector<const float*>& in, float* out) const override;
  std::string summary() const override;
  int stride = 2;
  float scale = 1;
};

// Channel concatenation of earlier layers (negative indices count back from this layer). With
// AlexeyAB's groups=G and group_id=K (yolov4-tiny), each input contributes only its K-th of G equal
// channel slices.
class RouteLayer : public Layer {
 public:
  RouteLayer(const CfgSection& section, int index);
  int groups = 1, group_id = 0;
  const char* type() const override { return "route"; }
  void plan(const std::vector<Shape>& inputs) override;
  void forward(const std::vector<const float*>& in, float* out) const override;
  std::string summary() const override;
};

// Darknet v3's [yolo]: logistic on x, y, objectness and class scores; w, h stay raw. Its training
// keys are kept for the trainer. AlexeyAB's keys: scale_x_y (x, y = logistic * s - (s - 1) / 2, so
// that a centre can reach its cell's edges), and for training iou_thresh (every anchor of the
// layer whose shape has IoU > iou_thresh with a truth learns it too, deltas averaged),
// iou_normalizer and obj_normalizer (factors on the box and objectness deltas), cls_normalizer
// (read; as in AlexeyAB's darknet it changes nothing without counters_per_class, which we do not
// read), iou_loss (mse, iou, giou, diou, ciou) and max_delta (a bound on the IoU losses' box
// deltas). Where a key is absent, the original Darknet's loss applies: its factors are 1, not
// AlexeyAB's iou_normalizer default of 0.75, which applies only with an IoU loss (a key only
// AlexeyAB's darknet has). nms_kind may be default or greedynms, which is our NMS (beta_nms
// belongs to diounms). jitter and resize (AlexeyAB's scale jitter) are the training loader's.
enum class IouLoss { mse, iou, giou, diou, ciou };

class YoloLayer : public Layer {
 public:
  explicit YoloLayer(const CfgSection& section);
  const char* type() const override { return "yolo"; }
  void plan(const std::vector<Shape>& inputs) override;
  void forward(const std::vector<const float*>& in, float* out) const override;
  std::string summary() const override;
  int classes = 20, total = 1;
  std::vector<int> mask;
  std::vector<float> anchors;  // total pairs (w, h) in network pixels
  float jitter = 0.2f, ignore_thresh = 0.5f, truth_thresh = 1;
  // AlexeyAB's multi-scale training (read from the last [yolo]): 0 off; 1 every 10 iterations a
  // size from 1/1.4 to 1.4 times the cfg's; another positive value is that factor instead of 1.4.
  float random = 0;
  float resize = 1;  // AlexeyAB's scale jitter of the training images, read from the last [yolo]
  float scale_x_y = 1, iou_thresh = 1, iou_normalizer = 1, obj_normalizer = 1, cls_normalizer = 1;
  IouLoss iou_loss = IouLoss::mse;
  float max_delta = 3.4028235e38f;  // AlexeyAB's FLT_MAX: no bound
};

// The layer of a section type; throws ModelError listing the known types.
std::unique_ptr<Layer> make_layer(const CfgSection& section, int index);

}  // namespace xyolo::infer
