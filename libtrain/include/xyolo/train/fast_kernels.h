// The training kernels the engine runs: the same contracts as the reference pairs of kernels.h
// (and checked against them in tests/libtrain), parallel over the batch with OpenMP.
//
// Convolutions take one of two paths, chosen per layer by its shape:
// - direct, for the wide layers with few channels (xYOLO's first layers, 3 -> 2 and 2 -> 4
//   channels at 256 and 128 px): the runtime's register-blocked direct convolution forward, and
//   direct weight-gradient and input-gradient loops, no im2col. There oneDNN pads to 16-channel
//   blocks and im2col writes 9 x C copies of the image: see docs/benchmarks.md for the measured
//   comparison.
// - oneDNN, for the rest: its convolution primitives on the whole
//   batch (onednn_conv.h), NCHW reordered to its blocked formats and back.
// - GEMM, the fallback (and with XYOLO_TRAIN_ONEDNN=0 in the environment, for comparisons): im2col
//   per image and oneDNN's sgemm (dnnl_sgemm) for the forward, the weight gradient and the column
//   gradient.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <vector>

#include "xyolo/train/kernels.h"

namespace xyolo::train {

class OnednnConvolution;

// Scratch the fast kernels reuse across layers and steps (per thread).
struct Workspace {
  std::vector<std::vector<float>> per_thread;            // im2col columns / padded inputs
  std::vector<std::vector<float>> gradients;             // per-thread weight-gradient partial sums
  std::vector<float> transposed;                         // flipped, transposed weights
  std::vector<std::vector<float>> input_gradient_slots;  // per thread: the direct input gradient
  std::vector<float> binary_gradient;              // XNOR: the gradient at the binarised input
  std::vector<std::vector<float>> image_gradient;  // per thread: one image's dL/d output
  std::vector<float> output_gradient;              // a batch's dL/d output
  // oneDNN's primitives, built on first use per shape (batch, in, out, size, stride, padding).
  std::map<std::array<int, 10>, std::shared_ptr<OnednnConvolution>> onednn;
};

enum class ConvPath { kDirect, kOnednn, kGemm };
ConvPath conv_path(const ConvShape& s);

// As conv2d_forward. With `moments`, also batch-norm's per-channel moments of the output (as
// batch_moments below gives them) when the direct path runs, taken from each image while it is in
// cache; on the other paths `moments` is left empty.
void conv2d_forward_fast(float* out, const float* in, const float* weights, const ConvShape& s,
                         Workspace& ws, std::vector<double>* moments = nullptr);
// As conv2d_backward (accumulates; d_in may be null).
void conv2d_backward_fast(float* d_in, float* d_weights, const float* d_out, const float* in,
                          const float* weights, const ConvShape& s, Workspace& ws);
class BatchnormGradient;
// The same with d_out produced by a batch-norm backward's second half: per image inside the
// direct path's loop, else for the whole batch first (into ws.output_gradient).
void conv2d_backward_fast(float* d_in, float* d_weights, const BatchnormGradient& d_out,
                          const float* in, const float* weights, const ConvShape& s, Workspace& ws);

// Whether conv_path may choose kOnednn (else kGemm); the default is on unless XYOLO_TRAIN_ONEDNN=0.
void use_onednn_convolutions(bool enabled);

// Threads the kernels use (OpenMP); 0 leaves OpenMP's default (OMP_NUM_THREADS or all cores).
void set_training_threads(int threads);

}  // namespace xyolo::train

namespace xyolo::train {

// Batch-norm's per-channel moments of one image (channels x spatial), in double: sums[c] += the
// sum of channel c, sums[channels + c] += the sum of its squares.
void add_channel_moments(const float* image, int channels, int spatial, double* sums);
// Those moments over a batch (2 x channels), in parallel.
std::vector<double> batch_moments(const float* x, int batch, int channels, int spatial);
// The batch statistics from the moments of `count` values per channel: the mean, Darknet's
// unbiased variance, and its update of the rolling statistics (which may be null).
void batchnorm_statistics(const double* sums, double count, int channels, float* mean,
                          float* variance, float* rolling_mean, float* rolling_variance);
// out = act((x - mean) / (sqrt(variance) + .000001f) * scale + bias), statistics given.
void batchnorm_activation_apply(float* out, const float* x, const float* mean,
                                const float* variance, const float* scale, const float* bias,
                                int batch, int channels, int spatial, infer::Activation activation);
// With leaky activation, that output max-pooled 2x2 with stride 2 on the way out and never
// written itself: out and argmax are what maxpool_forward_fast of it gives (argmax indexes x's
// batch), winner is x at each window's maximum. For a convolution whose only consumer is such a
// pool (maxpool_is_2x2_stride_2), xYOLO's layers 0-7: the full-resolution plane is neither
// written nor read again.
void batchnorm_leaky_maxpool(float* out, int32_t* argmax, float* winner, const float* x,
                             const float* mean, const float* variance, const float* scale,
                             const float* bias, int batch, infer::Shape in, infer::Shape pooled);
bool maxpool_is_2x2_stride_2(infer::Shape in, infer::Shape out, int size, int stride, int padding);

// Batch-norm in training mode fused with the activation, in two passes over x: per-channel sums
// (double) for the mean and the unbiased variance, then out = act((x - mean) / (sqrt(variance) +
// .000001f) * scale + bias). Rolling statistics as batchnorm_forward_train. Darknet's formulas;
// the sums' order differs (parallel), so results agree with the reference to rounding.
void batchnorm_activation_forward(float* out, float* mean, float* variance, const float* x,
                                  const float* scale, const float* bias, float* rolling_mean,
                                  float* rolling_variance, int batch, int channels, int spatial,
                                  infer::Activation activation);

// The backward of that pair, as activation_backward then batchnorm_backward (Darknet's gradient),
// in two passes: per-channel sums, then d_x (overwritten, not accumulated). Accumulates d_scale and
// d_bias. y is the forward's output (not read for leaky: its side of 0 is recomputed from x, scale
// and bias, which must be the forward's); the normalised value is recomputed from x.
void batchnorm_activation_backward(float* d_x, float* d_scale, float* d_bias, const float* d_out,
                                   const float* y, const float* x, const float* mean,
                                   const float* variance, const float* scale, const float* bias,
                                   int batch, int channels, int spatial,
                                   infer::Activation activation);

// The gradient at the output of a 2x2 stride-2 max-pool that is the layer's only consumer: the
// gradient at the layer's output is pooled[k] at argmax[k] (indices into the batch) and 0
// elsewhere, since such windows do not overlap. It is never written out whole.
struct PooledGradient {
  const float* pooled;
  const int32_t* argmax;
  const float* winner;  // x at argmax, as batchnorm_leaky_maxpool gives it
  int pooled_spatial;
};

// That backward in its two halves, so that the second can run one image at a time inside the
// convolution's backward (conv2d_backward_fast below): the gradient at the convolution's output is
// then never a batch-sized tensor written out and read back. The constructor is the first pass
// (per-channel sums over the batch; accumulates d_scale and d_bias); the pointers must outlive it.
class BatchnormGradient {
 public:
  BatchnormGradient(float* d_scale, float* d_bias, const float* d_out, const float* y,
                    const float* x, const float* mean, const float* variance, const float* scale,
                    const float* bias, int batch, int channels, int spatial,
                    infer::Activation activation);
  // The same with the gradient given by a max-pool after the layer; leaky activation only (y is
  // not kept, and leaky's slope is recomputed from x).
  BatchnormGradient(float* d_scale, float* d_bias, const PooledGradient& d_out, const float* x,
                    const float* mean, const float* variance, const float* scale, const float* bias,
                    int batch, int channels, int spatial);
  // dL/dx of image n (channels x spatial) into d_x.
  void image(int n, float* d_x) const;
  // Every image, in parallel: d_x is batch x channels x spatial.
  void all(float* d_x, int batch) const;

 private:
  // The members both constructors share, and the forward's affine map.
  BatchnormGradient(const float* d_out, const float* y, const float* x,
                    const PooledGradient& pooled, const float* mean, const float* variance,
                    const float* scale, const float* bias, int channels, int spatial,
                    infer::Activation activation);
  // From the sums S0 = sum d and S1 = sum d (x - mean), d = dL/d(pre-activation): the
  // parameters' gradients and the per-channel coefficients of d_x.
  void finish(const std::vector<double>& sums, double count, float* d_scale, float* d_bias,
              const float* mean, const float* variance, const float* scale);
  // image() where a 2x2 stride-2 pool passed the gradient.
  void pooled_image(int n, float* d_x) const;

  const float *d_out_, *y_, *x_;
  PooledGradient pooled_{};
  int channels_, spatial_;
  infer::Activation activation_;
  std::vector<float> forward_a_, forward_b_, ka_, kb_, kc_;
};

// Max-pool backward per image in parallel (windows may overlap within an image, never across).
void maxpool_backward_batched(float* d_in, const float* d_out, const int32_t* argmax, int batch,
                              size_t out_per_image);

}  // namespace xyolo::train

namespace xyolo::train {

// As maxpool_forward, per image in parallel, with the 2x2 stride-2 window unrolled.
void maxpool_forward_fast(float* out, int32_t* argmax, const float* in, int batch,
                          infer::Shape in_shape, infer::Shape out_shape, int size, int stride,
                          int padding);

}  // namespace xyolo::train
