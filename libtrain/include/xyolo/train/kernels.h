// Training kernels as explicit forward/backward pairs on batches (llm.c's habit). Tensors are
// float, batch-major then channel-major: [n][c][h][w]. Backward functions *accumulate* into their
// gradient outputs (the engine zeroes them once per step) and hold true gradients, dL/dx, not
// Darknet's negated `delta`. Semantics are the original Darknet's (Debian's), noted per function.
#pragma once

#include <cstdint>
#include <vector>

#include "xyolo/infer/layer.h"

namespace xyolo::train {

using infer::Shape;

// A 2-D convolution's geometry: in [n][c][h][w] -> out [n][filters][oh][ow].
struct ConvShape {
  int batch = 1;
  Shape in, out;
  int size = 3, stride = 1, padding = 1;
  int patch() const { return in.c * size * size; }  // weights per filter
};

// out = conv(in, weights), no bias. weights: [filters][c][size][size]. columns: scratch.
void conv2d_forward(float* out, const float* in, const float* weights, const ConvShape& s,
                    std::vector<float>& columns);

// The transpose of im2col for one image: d_in[c][y*stride - padding + i][x*stride - padding + j] +=
// columns[(c*size + i)*size + j][y*out.w + x] for every tap inside the input.
void col2im_add(const float* columns, Shape in_shape, int size, int stride, int padding,
                Shape out_shape, float* d_in);

// d_weights += sum_n d_out[n] (x) columns(in[n]); d_in += col2im(weights^T d_out[n]) (d_in may be
// null when the input needs no gradient, e.g. the image).
void conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* in,
                     const float* weights, const ConvShape& s, std::vector<float>& columns);

// Batch-norm in training mode, per channel over batch and space, as Darknet's
// forward_batchnorm_layer: mean, variance with 1/(n*spatial - 1), normalized = (x - mean) /
// (sqrt(variance) + .000001f), out = normalized * scale + bias; rolling_x = .99 * rolling_x + .01 *
// x. x: [n][c][spatial]; normalized and out may not alias x.
void batchnorm_forward_train(float* out, float* normalized, float* mean, float* variance,
                             const float* x, const float* scale, const float* bias,
                             float* rolling_mean, float* rolling_variance, int batch, int channels,
                             int spatial);

// Darknet's backward_batchnorm_layer. Kept as Darknet trains, though not the exact gradient of the
// forward: it treats the variance as biased (1/m where the forward divides by m - 1) and uses
// sqrt(variance + .00001f) where the forward has sqrt(variance) + .000001f; the error is O(1/m),
// m = batch x spatial. Accumulates d_scale, d_bias, d_x.
void batchnorm_backward(float* d_x, float* d_scale, float* d_bias, const float* d_out,
                        const float* x, const float* normalized, const float* mean,
                        const float* variance, const float* scale, int batch, int channels,
                        int spatial);

// Per-channel bias: out[n][c][p] += bias[c]; its backward d_bias[c] += sum d_out[n][c][p].
void bias_forward(float* out, const float* bias, int batch, int channels, int spatial);
void bias_backward(float* d_bias, const float* d_out, int batch, int channels, int spatial);

// leaky (x > 0 ? x : .1x), linear, logistic; backward from the activation's output y as Darknet
// does.
void activation_forward(float* x, size_t n, infer::Activation a);
void activation_backward(float* d_x, const float* d_y, const float* y, size_t n,
                         infer::Activation a);

// Darknet's max-pool (window start -padding/2, taps outside skipped), remembering the argmax.
// One (image, channel) plane of maxpool_forward: `plane` = image x channels + channel.
void maxpool_plane(float* out, int32_t* argmax, const float* in, int plane, Shape in_shape,
                   Shape out_shape, int size, int stride, int padding);
void maxpool_forward(float* out, int32_t* argmax, const float* in, int batch, Shape in_shape,
                     Shape out_shape, int size, int stride, int padding);
void maxpool_backward(float* d_in, const float* d_out, const int32_t* argmax, size_t out_count);

// Nearest upsampling by stride, times scale, and its backward (sum over each source pixel's
// copies).
void upsample_forward(float* out, const float* in, int batch, Shape in_shape, int stride,
                      float scale);
void upsample_backward(float* d_in, const float* d_out, int batch, Shape in_shape, int stride,
                       float scale);

// Route: channel concatenation of parts per batch item (each part its group_id-th of `groups`
// equal channel slices, AlexeyAB's [route] groups), and its backward (the split, added into the
// parts' gradients; a null part gradient is skipped).
void route_forward(float* out, const std::vector<const float*>& parts,
                   const std::vector<size_t>& part_sizes, int batch, int groups = 1,
                   int group_id = 0);
void route_backward(const std::vector<float*>& d_parts, const float* d_out,
                    const std::vector<size_t>& part_sizes, int batch, int groups = 1,
                    int group_id = 0);

}  // namespace xyolo::train
