// oneDNN's convolution primitives (forward_training, backward_data, backward_weights; formats
// `any`, created once per shape) behind the contracts of conv2d_forward / conv2d_backward, for the
// layers where they beat im2col + sgemm (conv_path in fast_conv.cpp; the measurement is in
// docs/benchmarks.md). Our tensors stay NCHW: inputs are reordered into the primitives' blocked
// formats and results reordered back, gradients with oneDNN's sum post-op so they accumulate.
#pragma once

#include <memory>

#include "xyolo/train/kernels.h"

namespace xyolo::train {

class OnednnConvolution {
 public:
  explicit OnednnConvolution(const ConvShape& shape);
  ~OnednnConvolution();
  OnednnConvolution(const OnednnConvolution&) = delete;
  OnednnConvolution& operator=(const OnednnConvolution&) = delete;

  // out = conv(in, weights), no bias; NCHW in and out, weights [filters][c][k][k].
  void forward(float* out, const float* in, const float* weights);
  // d_weights += dL/dW; d_in += dL/d in unless d_in is null.
  void backward(float* d_in, float* d_weights, const float* d_out, const float* in,
                const float* weights);

 private:
  struct Primitives;
  std::unique_ptr<Primitives> p_;
};

}  // namespace xyolo::train
