// Direct convolution for stride 1 (any size and padding), fused with batch-norm and activation:
// the fast path of ConvolutionalLayer. Private to libinfer.
#pragma once

#include "xyolo/infer/layer.h"

namespace xyolo::infer::kernels {

// out[f] = act(conv(in, w[f]) * scale[f] + shift[f]) for stride 1. `padded` is scratch for the
// zero-padded input. Runs the variant active_kernel() names.
void conv2d_stride1_fused(const float* in, Shape in_shape, const float* weights, int filters,
                          int size, int padding, const float* scale, const float* shift,
                          Activation activation, float* out, Shape out_shape,
                          std::vector<float>& padded);

}  // namespace xyolo::infer::kernels
