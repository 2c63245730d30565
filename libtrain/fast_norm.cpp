#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "xyolo/train/fast_kernels.h"

namespace xyolo::train {

namespace {

inline float activate(float v, infer::Activation a) {
  if (a == infer::Activation::kLeaky) return v > 0 ? v : float(.1 * v);
  if (a == infer::Activation::kLogistic) return float(1. / (1. + std::exp(double(-v))));
  return v;
}

inline float slope(float y, infer::Activation a) {
  if (a == infer::Activation::kLeaky) return y > 0 ? 1.f : .1f;
  if (a == infer::Activation::kLogistic) return y * (1 - y);
  return 1.f;
}

// Per-channel sums over the batch, reduced over threads: sums[k][c] for k < count.
template <typename PerImage>
std::vector<double> channel_sums(int batch, int channels, int count, PerImage per_image) {
  const int threads = omp_get_max_threads();
  std::vector<double> partial(size_t(threads) * count * channels, 0.0);
#pragma omp parallel for schedule(static)
  for (int n = 0; n < batch; ++n)
    per_image(n, partial.data() + size_t(omp_get_thread_num()) * count * channels);
  std::vector<double> sums(size_t(count) * channels, 0.0);
  for (int t = 0; t < threads; ++t)
    for (size_t i = 0; i < sums.size(); ++i) sums[i] += partial[size_t(t) * sums.size() + i];
  return sums;
}

// The forward's per-channel affine map, out = act(x * a + b); the backward recomputes it so that
// leaky's side of 0 is read from x (the same float operations give the same sign) instead of
// from y: one tensor fewer to stream twice.
void bn_affine(float scale, float bias, float mean, float variance, float& a, float& b) {
  const double denominator = std::sqrt(double(variance)) + .000001f;
  a = float(scale / denominator);
  b = float(bias - mean * scale / denominator);
}

// sum += p[i], squares += p[i]^2 over a channel's plane, in double.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void add_moments(
    const float* p, int spatial, double& sum, double& squares) {
  double s = 0, q = 0;
#pragma omp simd reduction(+ : s, q)
  for (int i = 0; i < spatial; ++i) s += p[i], q += double(p[i]) * p[i];
  sum += s, squares += q;
}

// s0 += sum d, s1 += sum d (x - mu) over a channel's plane, d = d_out * f'(pre-activation). The
// leaky slope is a select on x * a + b (branch-free: the sign is random, and the branch this
// replaced mispredicted half the time, 15x slower than the vector loop); local pointers, not the
// caller's captures, so the loop vectorises.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
add_gradient_sums(const float* d_out, const float* x, const float* y, int spatial, float a, float b,
                  float mu, infer::Activation activation, double& sum, double& dot) {
  double s0 = 0, s1 = 0;
  if (activation == infer::Activation::kLeaky) {
#pragma omp simd reduction(+ : s0, s1)
    for (int i = 0; i < spatial; ++i) {
      const float d = d_out[i] * (x[i] * a + b > 0 ? 1.f : .1f);
      s0 += d, s1 += d * (x[i] - mu);
    }
  } else {
    for (int i = 0; i < spatial; ++i) {
      const float d = d_out[i] * slope(y[i], activation);
      s0 += d, s1 += d * (x[i] - mu);
    }
  }
  sum += s0, dot += s1;
}

}  // namespace

void add_channel_moments(const float* image, int channels, int spatial, double* sums) {
  for (int c = 0; c < channels; ++c)
    add_moments(image + size_t(c) * spatial, spatial, sums[c], sums[channels + c]);
}

std::vector<double> batch_moments(const float* x, int batch, int channels, int spatial) {
  return channel_sums(batch, channels, 2, [&](int n, double* s) {
    add_channel_moments(x + size_t(n) * channels * spatial, channels, spatial, s);
  });
}

void batchnorm_statistics(const double* sums, double count, int channels, float* mean,
                          float* variance, float* rolling_mean, float* rolling_variance) {
  for (int c = 0; c < channels; ++c) {
    const double mu = sums[c] / count;
    mean[c] = float(mu);
    variance[c] = float(std::max(0.0, (sums[channels + c] - count * mu * mu) / (count - 1)));
    if (rolling_mean) rolling_mean[c] = .99f * rolling_mean[c] + .01f * mean[c];
    if (rolling_variance) rolling_variance[c] = .99f * rolling_variance[c] + .01f * variance[c];
  }
}

__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
batchnorm_activation_apply(float* out, const float* x, const float* mean, const float* variance,
                           const float* scale, const float* bias, int batch, int channels,
                           int spatial, infer::Activation activation) {
  std::vector<float> a(static_cast<size_t>(channels)), b(static_cast<size_t>(channels));
  for (int c = 0; c < channels; ++c)
    bn_affine(scale[c], bias[c], mean[c], variance[c], a[size_t(c)], b[size_t(c)]);
#pragma omp parallel for schedule(static)
  for (int n = 0; n < batch; ++n)
    for (int c = 0; c < channels; ++c) {
      const size_t at = (size_t(n) * channels + c) * spatial;
      const float ac = a[size_t(c)], bc = b[size_t(c)];
      if (activation == infer::Activation::kLeaky) {
#pragma omp simd
        for (int i = 0; i < spatial; ++i) {
          const float v = x[at + i] * ac + bc;
          out[at + i] = v > 0 ? v : .1f * v;
        }
      } else {
        for (int i = 0; i < spatial; ++i) out[at + i] = activate(x[at + i] * ac + bc, activation);
      }
    }
}

void batchnorm_activation_forward(float* out, float* mean, float* variance, const float* x,
                                  const float* scale, const float* bias, float* rolling_mean,
                                  float* rolling_variance, int batch, int channels, int spatial,
                                  infer::Activation activation) {
  const std::vector<double> sums = batch_moments(x, batch, channels, spatial);
  batchnorm_statistics(sums.data(), double(batch) * spatial, channels, mean, variance, rolling_mean,
                       rolling_variance);
  batchnorm_activation_apply(out, x, mean, variance, scale, bias, batch, channels, spatial,
                             activation);
}

BatchnormGradient::BatchnormGradient(const float* d_out, const float* y, const float* x,
                                     const PooledGradient& pooled, const float* mean,
                                     const float* variance, const float* scale, const float* bias,
                                     int channels, int spatial, infer::Activation activation)
    : d_out_(d_out),
      y_(y),
      x_(x),
      pooled_(pooled),
      channels_(channels),
      spatial_(spatial),
      activation_(activation),
      forward_a_(size_t(channels)),
      forward_b_(size_t(channels)),
      ka_(size_t(channels)),
      kb_(size_t(channels)),
      kc_(size_t(channels)) {
  for (int c = 0; c < channels; ++c)
    bn_affine(scale[c], bias[c], mean[c], variance[c], forward_a_[size_t(c)],
              forward_b_[size_t(c)]);
}

BatchnormGradient::BatchnormGradient(float* d_scale, float* d_bias, const float* d_out,
                                     const float* y, const float* x, const float* mean,
                                     const float* variance, const float* scale, const float* bias,
                                     int batch, int channels, int spatial,
                                     infer::Activation activation)
    : BatchnormGradient(d_out, y, x, PooledGradient{}, mean, variance, scale, bias, channels,
                        spatial, activation) {
  // S0 = sum d, S1 = sum d (x - mean), with d = dL/d(pre-activation); sum d * normalized is
  // S1 / (sqrt(variance) + .000001f).
  const std::vector<double> sums = channel_sums(batch, channels, 2, [&](int n, double* s) {
    for (int c = 0; c < channels; ++c) {
      const size_t at = (size_t(n) * channels + c) * spatial;
      add_gradient_sums(d_out + at, x + at, y + at, spatial, forward_a_[size_t(c)],
                        forward_b_[size_t(c)], mean[c], activation, s[c], s[channels + c]);
    }
  });
  finish(sums, double(batch) * spatial, d_scale, d_bias, mean, variance, scale);
}

namespace {

// add_gradient_sums over the positions a 2x2 stride-2 max-pool passed a gradient to (the rest
// have none), x there being the pool's winners.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
add_pooled_gradient_sums(const float* pooled, const float* winner, int count, float a, float b,
                         float mu, double& sum, double& dot) {
  double s0 = 0, s1 = 0;
#pragma omp simd reduction(+ : s0, s1)
  for (int k = 0; k < count; ++k) {
    const float v = winner[k];
    const float d = pooled[k] * (v * a + b > 0 ? 1.f : .1f);
    s0 += d, s1 += d * (v - mu);
  }
  sum += s0, dot += s1;
}

}  // namespace

BatchnormGradient::BatchnormGradient(float* d_scale, float* d_bias, const PooledGradient& d_out,
                                     const float* x, const float* mean, const float* variance,
                                     const float* scale, const float* bias, int batch, int channels,
                                     int spatial)
    // leaky's slope is recomputed from x: y is never read
    : BatchnormGradient(nullptr, x, x, d_out, mean, variance, scale, bias, channels, spatial,
                        infer::Activation::kLeaky) {
  const int per_plane = d_out.pooled_spatial;
  const std::vector<double> sums = channel_sums(batch, channels, 2, [&](int n, double* s) {
    for (int c = 0; c < channels; ++c) {
      const size_t at = (size_t(n) * channels + c) * per_plane;
      add_pooled_gradient_sums(d_out.pooled + at, d_out.winner + at, per_plane,
                               forward_a_[size_t(c)], forward_b_[size_t(c)], mean[c], s[c],
                               s[channels + c]);
    }
  });
  finish(sums, double(batch) * spatial, d_scale, d_bias, mean, variance, scale);
}

void BatchnormGradient::finish(const std::vector<double>& sums, double count, float* d_scale,
                               float* d_bias, const float* mean, const float* variance,
                               const float* scale) {
  for (int c = 0; c < channels_; ++c) {
    const double s0 = sums[size_t(c)], s1 = sums[size_t(channels_ + c)];
    d_bias[c] += float(s0);
    d_scale[c] += float(s1 / (std::sqrt(double(variance[c])) + .000001f));
    const double v = double(variance[c] + .00001f);
    const double mean_delta = scale[c] * s0 * (-1. / std::sqrt(v));
    const double variance_delta = scale[c] * s1 * -.5 * std::pow(v, -1.5);
    // d_x = d * scale / sqrt(v) + variance_delta * 2 (x - mean) / count + mean_delta / count
    ka_[size_t(c)] = float(scale[c] / std::sqrt(v));
    kb_[size_t(c)] = float(variance_delta * 2 / count);
    kc_[size_t(c)] = float(mean_delta / count - variance_delta * 2 * mean[c] / count);
  }
}

namespace {

__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
bn_input_gradient(float* d_x, const float* d_out, const float* x, const float* y, int spatial,
                  float forward_a, float forward_b, float a, float b, float k,
                  infer::Activation activation) {
  if (activation == infer::Activation::kLeaky) {
#pragma omp simd
    for (int i = 0; i < spatial; ++i)
      d_x[i] = d_out[i] * (x[i] * forward_a + forward_b > 0 ? 1.f : .1f) * a + x[i] * b + k;
  } else {
    for (int i = 0; i < spatial; ++i)
      d_x[i] = d_out[i] * slope(y[i], activation) * a + x[i] * b + k;
  }
}

// d_x = x b + k: batch-norm's input gradient where dL/dy is 0.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
bn_affine_gradient(float* d_x, const float* x, int spatial, float b, float k) {
#pragma omp simd
  for (int i = 0; i < spatial; ++i) d_x[i] = x[i] * b + k;
}

// d_x[argmax - base] += d slope(winner) a for one plane of a 2x2 stride-2 pool's gradient.
void add_winner_gradients(float* d_x, const float* pooled, const float* winner,
                          const int32_t* argmax, int count, size_t base, float forward_a,
                          float forward_b, float a) {
  for (int k = 0; k < count; ++k)
    d_x[size_t(argmax[k]) - base] +=
        pooled[k] * (winner[k] * forward_a + forward_b > 0 ? 1.f : .1f) * a;
}

}  // namespace

void BatchnormGradient::image(int n, float* d_x) const {
  if (pooled_.pooled) return pooled_image(n, d_x);
  for (int c = 0; c < channels_; ++c) {
    const size_t at = (size_t(n) * channels_ + c) * spatial_, local = size_t(c) * spatial_;
    const size_t k = size_t(c);
    bn_input_gradient(d_x + local, d_out_ + at, x_ + at, y_ + at, spatial_, forward_a_[k],
                      forward_b_[k], ka_[k], kb_[k], kc_[k], activation_);
  }
}

// Where the pool passed no gradient, d_x is x b + k; its winners add their d slope a: one pass
// over the image and a scatter of a quarter of it, where spreading the pool's gradient over a
// zeroed image and then taking every position's slope took a memset and two passes.
void BatchnormGradient::pooled_image(int n, float* d_x) const {
  for (int c = 0; c < channels_; ++c) {
    const size_t at = (size_t(n) * channels_ + c) * spatial_, k = size_t(c);
    bn_affine_gradient(d_x + size_t(c) * spatial_, x_ + at, spatial_, kb_[k], kc_[k]);
    const size_t first = (size_t(n) * channels_ + c) * pooled_.pooled_spatial;
    add_winner_gradients(d_x, pooled_.pooled + first, pooled_.winner + first,
                         pooled_.argmax + first, pooled_.pooled_spatial,
                         size_t(n) * channels_ * spatial_, forward_a_[k], forward_b_[k], ka_[k]);
  }
}

void batchnorm_activation_backward(float* d_x, float* d_scale, float* d_bias, const float* d_out,
                                   const float* y, const float* x, const float* mean,
                                   const float* variance, const float* scale, const float* bias,
                                   int batch, int channels, int spatial,
                                   infer::Activation activation) {
  const BatchnormGradient gradient(d_scale, d_bias, d_out, y, x, mean, variance, scale, bias, batch,
                                   channels, spatial, activation);
  gradient.all(d_x, batch);
}

void BatchnormGradient::all(float* d_x, int batch) const {
#pragma omp parallel for schedule(static)
  for (int n = 0; n < batch; ++n) image(n, d_x + size_t(n) * channels_ * spatial_);
}

void maxpool_backward_batched(float* d_in, const float* d_out, const int32_t* argmax, int batch,
                              size_t per_image) {
#pragma omp parallel for schedule(static)
  for (int n = 0; n < batch; ++n)
    for (size_t k = size_t(n) * per_image; k < size_t(n + 1) * per_image; ++k)
      if (argmax[k] >= 0) d_in[argmax[k]] += d_out[k];
}

}  // namespace xyolo::train

namespace xyolo::train {

namespace {

// One output row of a 2x2 stride-2 max-pool: selects, not branches (which side wins is data, and
// the branches mispredicted: 18 ms for xYOLO's first pool at batch 64, one thread, before this).
// Darknet's order: the first of equal values wins.
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void maxpool2x2_row(
    const float* top, const float* bottom, int32_t top_index, int32_t row_stride, int width,
    float* out, int32_t* argmax) {
#pragma omp simd
  for (int x = 0; x < width; ++x) {
    const float a = top[2 * x], b = top[2 * x + 1], c = bottom[2 * x], d = bottom[2 * x + 1];
    const int32_t at = top_index + 2 * x;
    float best = a;
    int32_t where = at;
    where = b > best ? at + 1 : where, best = b > best ? b : best;
    where = c > best ? at + row_stride : where, best = c > best ? c : best;
    where = d > best ? at + row_stride + 1 : where, best = d > best ? d : best;
    out[x] = best, argmax[x] = where;
  }
}

}  // namespace

bool maxpool_is_2x2_stride_2(infer::Shape in, infer::Shape out, int size, int stride, int padding) {
  const int offset = -padding / 2;
  return size == 2 && stride == 2 && offset == 0 && 2 * out.h <= in.h && 2 * out.w <= in.w;
}

void maxpool_forward_fast(float* out, int32_t* argmax, const float* in, int batch, infer::Shape s,
                          infer::Shape o, int size, int stride, int padding) {
  const bool two_by_two = maxpool_is_2x2_stride_2(s, o, size, stride, padding);
#pragma omp parallel for schedule(static)
  for (int nc = 0; nc < batch * o.c; ++nc) {
    if (!two_by_two) {
      maxpool_plane(out, argmax, in, nc, s, o, size, stride, padding);
      continue;
    }
    const size_t in_base = size_t(nc) * s.h * s.w, out_base = size_t(nc) * o.h * o.w;
    for (int y = 0; y < o.h; ++y) {
      const size_t top = in_base + size_t(2 * y) * s.w;
      maxpool2x2_row(in + top, in + top + s.w, int32_t(top), s.w, o.w,
                     out + out_base + size_t(y) * o.w, argmax + out_base + size_t(y) * o.w);
    }
  }
}

namespace {

// One pooled row of leaky(x * a + b) from the two rows of x under it: what
// batchnorm_activation_apply's arithmetic then maxpool2x2_row give, with winner = x at each
// window's maximum (the backward's gradient sums read it there instead of gathering from x).
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void leaky_pool_row(
    const float* top, const float* bottom, float a, float b, int32_t top_index, int32_t row_stride,
    int width, float* out, int32_t* argmax, float* winner) {
  const auto leaky = [](float v) { return v > 0 ? v : .1f * v; };
#pragma omp simd
  for (int x = 0; x < width; ++x) {
    const float pa = top[2 * x], pb = top[2 * x + 1], pc = bottom[2 * x], pd = bottom[2 * x + 1];
    const float va = leaky(pa * a + b), vb = leaky(pb * a + b), vc = leaky(pc * a + b),
                vd = leaky(pd * a + b);
    const int32_t at = top_index + 2 * x;
    float best = va, from = pa;
    int32_t where = at;
    bool wins = vb > best;
    where = wins ? at + 1 : where, from = wins ? pb : from, best = wins ? vb : best;
    wins = vc > best;
    where = wins ? at + row_stride : where, from = wins ? pc : from, best = wins ? vc : best;
    wins = vd > best;
    where = wins ? at + row_stride + 1 : where, from = wins ? pd : from, best = wins ? vd : best;
    out[x] = best, argmax[x] = where, winner[x] = from;
  }
}

}  // namespace

void batchnorm_leaky_maxpool(float* out, int32_t* argmax, float* winner, const float* x,
                             const float* mean, const float* variance, const float* scale,
                             const float* bias, int batch, infer::Shape s, infer::Shape o) {
  std::vector<float> a(size_t(o.c)), b(size_t(o.c));
  for (int c = 0; c < o.c; ++c)
    bn_affine(scale[c], bias[c], mean[c], variance[c], a[size_t(c)], b[size_t(c)]);
#pragma omp parallel for schedule(static)
  for (int nc = 0; nc < batch * o.c; ++nc) {
    const size_t c = size_t(nc % o.c);
    const size_t in_base = size_t(nc) * s.h * s.w, out_base = size_t(nc) * o.h * o.w;
    for (int y = 0; y < o.h; ++y) {
      const size_t top = in_base + size_t(2 * y) * s.w, at = out_base + size_t(y) * o.w;
      leaky_pool_row(x + top, x + top + s.w, a[c], b[c], int32_t(top), s.w, o.w, out + at,
                     argmax + at, winner + at);
    }
  }
}

}  // namespace xyolo::train
