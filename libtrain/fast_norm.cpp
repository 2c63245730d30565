#include <omp.h>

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

__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
batchnorm_activation_forward(float* out, float* mean, float* variance, const float* x,
                             const float* scale, const float* bias, float* rolling_mean,
                             float* rolling_variance, int batch, int channels, int spatial,
                             infer::Activation activation) {
  const std::vector<double> sums = channel_sums(batch, channels, 2, [&](int n, double* s) {
    for (int c = 0; c < channels; ++c)
      add_moments(x + (size_t(n) * channels + c) * spatial, spatial, s[c], s[channels + c]);
  });
  const double m = double(batch) * spatial;
  std::vector<float> a(static_cast<size_t>(channels)), b(static_cast<size_t>(channels));
  for (int c = 0; c < channels; ++c) {
    const double mu = sums[size_t(c)] / m;
    mean[c] = float(mu);
    variance[c] = float(std::max(0.0, (sums[size_t(channels + c)] - m * mu * mu) / (m - 1)));
    bn_affine(scale[c], bias[c], mean[c], variance[c], a[size_t(c)], b[size_t(c)]);
    if (rolling_mean) rolling_mean[c] = .99f * rolling_mean[c] + .01f * mean[c];
    if (rolling_variance) rolling_variance[c] = .99f * rolling_variance[c] + .01f * variance[c];
  }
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

BatchnormGradient::BatchnormGradient(float* d_scale, float* d_bias, const float* d_out,
                                     const float* y, const float* x, const float* mean,
                                     const float* variance, const float* scale, const float* bias,
                                     int batch, int channels, int spatial,
                                     infer::Activation activation)
    : d_out_(d_out),
      y_(y),
      x_(x),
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
  // S0 = sum d, S1 = sum d (x - mean), with d = dL/d(pre-activation); sum d * normalized is
  // S1 / (sqrt(variance) + .000001f).
  const std::vector<double> sums = channel_sums(batch, channels, 2, [&](int n, double* s) {
    for (int c = 0; c < channels; ++c) {
      const size_t at = (size_t(n) * channels + c) * spatial;
      add_gradient_sums(d_out + at, x + at, y + at, spatial, forward_a_[size_t(c)],
                        forward_b_[size_t(c)], mean[c], activation, s[c], s[channels + c]);
    }
  });
  const double count = double(batch) * spatial;
  for (int c = 0; c < channels; ++c) {
    const double s0 = sums[size_t(c)], s1 = sums[size_t(channels + c)];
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

}  // namespace

void BatchnormGradient::image(int n, float* d_x) const {
  for (int c = 0; c < channels_; ++c) {
    const size_t at = (size_t(n) * channels_ + c) * spatial_, local = size_t(c) * spatial_;
    const size_t k = size_t(c);
    bn_input_gradient(d_x + local, d_out_ + at, x_ + at, y_ + at, spatial_, forward_a_[k],
                      forward_b_[k], ka_[k], kb_[k], kc_[k], activation_);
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

void maxpool_forward_fast(float* out, int32_t* argmax, const float* in, int batch, infer::Shape s,
                          infer::Shape o, int size, int stride, int padding) {
  const int offset = -padding / 2;
  const bool two_by_two =
      size == 2 && stride == 2 && offset == 0 && 2 * o.h <= s.h && 2 * o.w <= s.w;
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

}  // namespace xyolo::train
