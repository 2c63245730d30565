// The training engine: a Darknet network's forward pass with saved activations, the YOLO loss, the
// backward pass and Darknet's update, layer by layer, on batches. Buffers are planned once for a
// batch size; a step allocates nothing but the loss' scratch.
//
//   infer::Network net = infer::Network::from_cfg_file("xyolo.cfg");
//   Engine engine(net, 64);
//   float loss = engine.forward_backward(images, truths);   // images: 64 x 3 x H x W
//   engine.update(rate, 64);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xyolo/infer/network.h"
#include "xyolo/train/fast_kernels.h"
#include "xyolo/train/kernels.h"
#include "xyolo/train/yolo_loss.h"

namespace xyolo::train {

// kFast: the kernels of fast_kernels.h (OpenMP, oneDNN). kReference: the portable pairs of
// kernels.h in Darknet's own float arithmetic and order, what the golden test against
// libdarknet.so runs; the fast ones sum in another order (and batch-norm's statistics in double),
// so they agree with Darknet to rounding, not bit for bit. XYOLO_TRAIN_KERNELS=reference in the
// environment forces kReference.
enum class Kernels { kFast, kReference };

class Engine {
 public:
  Engine(infer::Network& network, int batch, Kernels kernels = Kernels::kFast);

  // Forward in training mode (batch statistics, rolling statistics updated as Darknet does), the
  // YOLO losses, and the backward pass accumulating every parameter's gradient. Returns Darknet's
  // printed loss for this mini-batch: the mean over YOLO layers of their cost, divided by the
  // batch.
  float forward_backward(const float* images, const std::vector<std::vector<TruthBox>>& truths);

  // Darknet's SGD step for every convolution (see optimizer.h) and zeroed gradients.
  void update(float rate, int images_per_update);

  // Trains on another input size from the next step on (multi-scale training): the network's
  // shapes and every activation buffer are planned again; parameters, gradients and momentum are
  // kept. Nothing happens when the size is the network's already.
  void resize_input(int width, int height);

  int batch() const { return batch_; }
  // The output of layer i for the whole batch ([batch][c][h][w]) and its gradient (dL/d output).
  // Both are empty for a convolution that pools_into_next: its output is never stored.
  const std::vector<float>& output(size_t layer) const { return layers_[layer].output; }
  const std::vector<float>& gradient(size_t layer) const { return layers_[layer].d_output; }
  // A convolution's parameter gradients: weights, biases, batch-norm scales.
  const std::vector<float>& weight_gradient(size_t layer) const { return layers_[layer].d_weights; }
  const std::vector<float>& bias_gradient(size_t layer) const { return layers_[layer].d_biases; }
  const std::vector<float>& scale_gradient(size_t layer) const { return layers_[layer].d_scales; }
  const std::vector<YoloStats>& yolo_stats() const { return yolo_stats_; }
  // Whether the fast kernels run layer i, a batch-normalised leaky convolution, together with the
  // 2x2 stride-2 max-pool after it, its only consumer (xYOLO's layers 0, 2, 4 and 6): the
  // full-resolution output is never written, nor its gradient (the pool's time counts in the
  // convolution's).
  bool pools_into_next(size_t layer) const { return layers_[layer].pools_next; }

  // Wall seconds spent per layer in forward and backward since construction (the loss counts in
  // its [yolo] layer's backward), for benchmarks and `xyolo train --profile`.
  const std::vector<double>& forward_seconds() const { return forward_seconds_; }
  const std::vector<double>& backward_seconds() const { return backward_seconds_; }

  // Every tensor a checkpoint must hold to continue exactly: per convolution, Darknet's parameter
  // order (biases, scales, rolling mean, rolling variance, weights), then their momentum buffers.
  struct StateTensor {
    size_t layer;
    std::string name;
    std::vector<float>* values;
  };
  std::vector<StateTensor> state_tensors();

 private:
  struct LayerState {
    std::vector<float> output, d_output;  // [batch x out]
    std::vector<float> pre_norm;          // batch-norm: the convolution's output
    std::vector<float> normalized;        // the reference batch-norm's normalised values
    std::vector<float> mean, variance;    // batch statistics
    std::vector<float> binary_input, binary_weights;  // XNOR
    std::vector<int32_t> argmax;                      // max-pool
    std::vector<float> d_weights, d_biases, d_scales;
    std::vector<float> v_weights, v_biases, v_scales;  // momentum
    bool pools_next = false;                           // see pools_into_next
    std::vector<float> pool_winners;  // then: the pre-norm value at each pooled maximum
  };
  bool can_pool_into_next(size_t i) const;
  void plan_activations();  // the buffers of batch x a layer's output, from its shapes
  void forward_layer(size_t i, const float* images);
  void backward_layer(size_t i, const float* images);
  const float* input_of(size_t i, size_t k, const float* images) const;
  void conv_forward(float* y, const float* x, const float* w, const ConvShape& cs,
                    std::vector<double>* moments);
  void conv_backward(float* d_in, float* d_w, const float* d_y, const float* x, const float* w,
                     const ConvShape& cs);
  float* input_gradient_of(size_t i, size_t k);

  infer::Network& net_;
  int batch_;
  std::vector<LayerState> layers_;
  Workspace workspace_;         // the fast kernels' scratch
  std::vector<float> columns_;  // the reference kernels' scratch
  bool reference_ = false;
  std::vector<float> scratch_, pre_norm_gradient_;  // reused by every layer, every step
  std::vector<double> moments_;                     // batch-norm's sums, every layer
  std::vector<YoloStats> yolo_stats_;
  std::vector<double> forward_seconds_, backward_seconds_;
};

}  // namespace xyolo::train
