// XNOR convolutions in training, as Darknet's GPU path trains them (the straight-through
// estimator); Darknet's CPU backward is not straight-through (it uses the real input and weights),
// which is why its CPU training of the paper's cfg diverges. Forward equals the runtime's XNOR
// kernel: inputs binarised as x > 0 ? 1 : -1, weights as sign(w) * mean|w| per filter, padding 0.
#pragma once

#include <vector>

#include "xyolo/train/fast_kernels.h"
#include "xyolo/train/kernels.h"

namespace xyolo::train {

// binary_input = x > 0 ? 1 : -1; binary_weights[f] = (w > 0 ? 1 : -1) * mean_k |w[f][k]|.
void binarize_input(std::vector<float>& binary_input, const float* x, size_t n);
void binarize_weights(std::vector<float>& binary_weights, const std::vector<float>& weights,
                      int filters);

// Straight-through backward of out = conv(binary_input, binary_weights):
//   d_weights += dL/d(binary_weights) (computed against the binarised input; mean|w| held constant)
//   d_in += (conv-transpose with the binarised weights) * 1{|x| < 1} (hardtanh's gradient on x).
void xnor_conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* x,
                          const std::vector<float>& binary_input,
                          const std::vector<float>& binary_weights, const ConvShape& s,
                          std::vector<float>& columns);
// The same on the fast kernels.
void xnor_conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* x,
                          const std::vector<float>& binary_input,
                          const std::vector<float>& binary_weights, const ConvShape& s,
                          Workspace& ws);

}  // namespace xyolo::train
