// The portable reference training kernels. Fast variants come later behind the same functions,
// checked against these (tests/libtrain).
#include "xyolo/train/kernels.h"

#include "xyolo/infer/kernels.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

namespace xyolo::train {

// Each column's entry added to the input pixel it was copied from; x restricted to the columns
// whose pixel lies inside the input, so the inner loop has no test.
void col2im_add(const float* columns, Shape s, int size, int stride, int padding, Shape o,
                float* d_in) {
  const int spatial = o.h * o.w;
  for (int c = 0; c < s.c; ++c)
    for (int i = 0; i < size; ++i)
      for (int j = 0; j < size; ++j) {
        const float* row = columns + size_t((c * size + i) * size + j) * spatial;
        for (int y = 0; y < o.h; ++y) {
          const int iy = y * stride - padding + i;
          if (iy < 0 || iy >= s.h) continue;
          float* dst = d_in + (size_t(c) * s.h + iy) * s.w;
          const float* src = row + y * o.w;
          const int x0 = std::max(0, (padding - j + stride - 1) / stride);
          const int x1 = std::min(o.w, (s.w + padding - j + stride - 1) / stride);
          if (stride == 1)
            for (int x = x0; x < x1; ++x) dst[x - padding + j] += src[x];
          else
            for (int x = x0; x < x1; ++x) dst[x * stride - padding + j] += src[x];
        }
      }
}

void conv2d_forward(float* out, const float* in, const float* weights, const ConvShape& s,
                    std::vector<float>& columns) {
  const int k = s.patch(), spatial = s.out.h * s.out.w, filters = s.out.c;
  columns.resize(size_t(k) * spatial);
  for (int n = 0; n < s.batch; ++n) {
    infer::kernels::im2col(in + size_t(n) * s.in.size(), s.in, s.size, s.stride, s.padding, s.out,
                           columns.data());
    float* o = out + size_t(n) * s.out.size();
    std::memset(o, 0, sizeof(float) * s.out.size());
    for (int f = 0; f < filters; ++f)
      for (int kk = 0; kk < k; ++kk) {
        const float w = weights[size_t(f) * k + kk];
        const float* src = columns.data() + size_t(kk) * spatial;
        float* dst = o + size_t(f) * spatial;
        for (int p = 0; p < spatial; ++p) dst[p] += w * src[p];
      }
  }
}

void conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* in,
                     const float* weights, const ConvShape& s, std::vector<float>& columns) {
  const int k = s.patch(), spatial = s.out.h * s.out.w, filters = s.out.c;
  columns.resize(size_t(k) * spatial);
  for (int n = 0; n < s.batch; ++n) {
    const float* g = d_out + size_t(n) * s.out.size();
    infer::kernels::im2col(in + size_t(n) * s.in.size(), s.in, s.size, s.stride, s.padding, s.out,
                           columns.data());
    for (int f = 0; f < filters; ++f)  // dW[f][kk] += sum_p dOut[f][p] * col[kk][p]
      for (int kk = 0; kk < k; ++kk) {
        const float* src = columns.data() + size_t(kk) * spatial;
        const float* gf = g + size_t(f) * spatial;
        float sum = 0;
        for (int p = 0; p < spatial; ++p) sum += gf[p] * src[p];
        d_weights[size_t(f) * k + kk] += sum;
      }
    if (!d_in) continue;
    std::fill(columns.begin(), columns.end(), 0.f);  // dCol = W^T dOut
    for (int f = 0; f < filters; ++f)
      for (int kk = 0; kk < k; ++kk) {
        const float w = weights[size_t(f) * k + kk];
        const float* gf = g + size_t(f) * spatial;
        float* dst = columns.data() + size_t(kk) * spatial;
        for (int p = 0; p < spatial; ++p) dst[p] += w * gf[p];
      }
    col2im_add(columns.data(), s.in, s.size, s.stride, s.padding, s.out,
               d_in + size_t(n) * s.in.size());
  }
}

void batchnorm_forward_train(float* out, float* normalized, float* mean, float* variance,
                             const float* x, const float* scale, const float* bias,
                             float* rolling_mean, float* rolling_variance, int batch, int channels,
                             int spatial) {
  // Float sums in Darknet's order (mean_cpu, variance_cpu), so the statistics are bit-identical to
  // Darknet's: a difference in the last bit can flip a later max-pool's argmax or a leaky's side.
  const float mean_scale = 1.f / float(batch * spatial),
              variance_scale = 1.f / float(batch * spatial - 1);
  for (int c = 0; c < channels; ++c) {
    float sum = 0;
    for (int n = 0; n < batch; ++n)
      for (int p = 0; p < spatial; ++p) sum += x[(size_t(n) * channels + c) * spatial + p];
    mean[c] = sum * mean_scale;
    float squares = 0;
    for (int n = 0; n < batch; ++n)
      for (int p = 0; p < spatial; ++p)
        squares += std::pow(x[(size_t(n) * channels + c) * spatial + p] - mean[c], 2.f);
    variance[c] = squares * variance_scale;
    const double denominator = std::sqrt(double(variance[c])) + .000001f;  // C's sqrt: double
    for (int n = 0; n < batch; ++n)
      for (int p = 0; p < spatial; ++p) {
        const size_t i = (size_t(n) * channels + c) * spatial + p;
        normalized[i] = float((x[i] - mean[c]) / denominator);
        out[i] = normalized[i] * scale[c] + bias[c];
      }
    if (rolling_mean) rolling_mean[c] = .99f * rolling_mean[c] + .01f * mean[c];
    if (rolling_variance) rolling_variance[c] = .99f * rolling_variance[c] + .01f * variance[c];
  }
}

void batchnorm_backward(float* d_x, float* d_scale, float* d_bias, const float* d_out,
                        const float* x, const float* normalized, const float* mean,
                        const float* variance, const float* scale, int batch, int channels,
                        int spatial) {
  // Darknet's arithmetic, float sums and its double factors (backward_bias, backward_scale_cpu,
  // mean_delta_cpu, variance_delta_cpu, normalize_delta_cpu), so the golden test can be tight.
  std::vector<float> g(size_t(batch) * channels * spatial);
  for (int c = 0; c < channels; ++c) {
    float sum_scale = 0;
    for (int n = 0; n < batch; ++n) {
      float sum_bias = 0;
      for (int p = 0; p < spatial; ++p) {
        const size_t i = (size_t(n) * channels + c) * spatial + p;
        sum_bias += d_out[i];
        sum_scale += d_out[i] * normalized[i];
        g[i] = d_out[i] * scale[c];  // the gradient at the normalized value
      }
      d_bias[c] += sum_bias;
    }
    d_scale[c] += sum_scale;
  }
  const int count = spatial * batch;
  for (int c = 0; c < channels; ++c) {
    float mean_delta = 0, variance_delta = 0;
    for (int n = 0; n < batch; ++n)
      for (int p = 0; p < spatial; ++p) {
        const size_t i = (size_t(n) * channels + c) * spatial + p;
        mean_delta += g[i];
        variance_delta += g[i] * (x[i] - mean[c]);
      }
    mean_delta *= (-1. / std::sqrt(double(variance[c] + .00001f)));
    variance_delta *= -.5 * std::pow(double(variance[c] + .00001f), double(float(-3. / 2.)));
    for (int n = 0; n < batch; ++n)
      for (int p = 0; p < spatial; ++p) {
        const size_t i = (size_t(n) * channels + c) * spatial + p;
        d_x[i] += float(g[i] * 1. / (std::sqrt(double(variance[c] + .00001f))) +
                        variance_delta * 2. * (x[i] - mean[c]) / count + mean_delta / count);
      }
  }
}

void bias_forward(float* out, const float* bias, int batch, int channels, int spatial) {
  for (int n = 0; n < batch; ++n)
    for (int c = 0; c < channels; ++c) {
      float* o = out + (size_t(n) * channels + c) * spatial;
      for (int p = 0; p < spatial; ++p) o[p] += bias[c];
    }
}

void bias_backward(float* d_bias, const float* d_out, int batch, int channels, int spatial) {
  for (int n = 0; n < batch; ++n)
    for (int c = 0; c < channels; ++c) {
      const float* g = d_out + (size_t(n) * channels + c) * spatial;
      float sum = 0;
      for (int p = 0; p < spatial; ++p) sum += g[p];
      d_bias[c] += sum;
    }
}

void activation_forward(float* x, size_t n, infer::Activation a) {
  // Darknet's constants are doubles (.1 * x, 1. / (1. + exp(-x))): the same rounding, so a value
  // near 0 falls on the same side of leaky's kink as in Darknet.
  if (a == infer::Activation::kLeaky)
    for (size_t i = 0; i < n; ++i) x[i] = x[i] > 0 ? x[i] : float(.1 * x[i]);
  else if (a == infer::Activation::kLogistic)
    for (size_t i = 0; i < n; ++i) x[i] = float(1. / (1. + std::exp(double(-x[i]))));
}

void activation_backward(float* d_x, const float* d_y, const float* y, size_t n,
                         infer::Activation a) {
  for (size_t i = 0; i < n; ++i) {
    const float slope = a == infer::Activation::kLeaky      ? (y[i] > 0 ? 1.f : .1f)
                        : a == infer::Activation::kLogistic ? y[i] * (1 - y[i])
                                                            : 1.f;
    d_x[i] += d_y[i] * slope;
  }
}

void maxpool_plane(float* out, int32_t* argmax, const float* in, int plane, Shape s, Shape o,
                   int size, int stride, int padding) {
  const int offset = -padding / 2;
  const size_t in_base = size_t(plane) * s.h * s.w, out_base = size_t(plane) * o.h * o.w;
  for (int y = 0; y < o.h; ++y)
    for (int x = 0; x < o.w; ++x) {
      float best = -FLT_MAX;
      int32_t where = -1;
      for (int i = 0; i < size; ++i)
        for (int j = 0; j < size; ++j) {
          const int iy = offset + y * stride + i, ix = offset + x * stride + j;
          if (iy < 0 || iy >= s.h || ix < 0 || ix >= s.w) continue;
          const int32_t index = int32_t(in_base + size_t(iy) * s.w + ix);
          if (in[index] > best) best = in[index], where = index;
        }
      out[out_base + size_t(y) * o.w + x] = best;
      argmax[out_base + size_t(y) * o.w + x] = where;
    }
}

void maxpool_forward(float* out, int32_t* argmax, const float* in, int batch, Shape s, Shape o,
                     int size, int stride, int padding) {
  for (int plane = 0; plane < batch * o.c; ++plane)
    maxpool_plane(out, argmax, in, plane, s, o, size, stride, padding);
}

void maxpool_backward(float* d_in, const float* d_out, const int32_t* argmax, size_t out_count) {
  for (size_t k = 0; k < out_count; ++k)
    if (argmax[k] >= 0) d_in[argmax[k]] += d_out[k];
}

void upsample_forward(float* out, const float* in, int batch, Shape s, int stride, float scale) {
  const int oh = s.h * stride, ow = s.w * stride;
  for (int n = 0; n < batch; ++n)
    for (int c = 0; c < s.c; ++c)
      for (int y = 0; y < oh; ++y)
        for (int x = 0; x < ow; ++x)
          out[((size_t(n) * s.c + c) * oh + y) * ow + x] =
              scale * in[((size_t(n) * s.c + c) * s.h + y / stride) * s.w + x / stride];
}

void upsample_backward(float* d_in, const float* d_out, int batch, Shape s, int stride,
                       float scale) {
  const int oh = s.h * stride, ow = s.w * stride;
  for (int n = 0; n < batch; ++n)
    for (int c = 0; c < s.c; ++c)
      for (int y = 0; y < oh; ++y)
        for (int x = 0; x < ow; ++x)
          d_in[((size_t(n) * s.c + c) * s.h + y / stride) * s.w + x / stride] +=
              scale * d_out[((size_t(n) * s.c + c) * oh + y) * ow + x];
}

void route_forward(float* out, const std::vector<const float*>& parts,
                   const std::vector<size_t>& sizes, int batch, int groups, int group_id) {
  for (int n = 0; n < batch; ++n)
    for (size_t k = 0; k < parts.size(); ++k) {
      const size_t part = sizes[k] / size_t(groups);
      std::memcpy(out, parts[k] + size_t(n) * sizes[k] + part * size_t(group_id),
                  sizeof(float) * part);
      out += part;
    }
}

void route_backward(const std::vector<float*>& d_parts, const float* d_out,
                    const std::vector<size_t>& sizes, int batch, int groups, int group_id) {
  for (int n = 0; n < batch; ++n)
    for (size_t k = 0; k < d_parts.size(); ++k) {
      const size_t part = sizes[k] / size_t(groups);
      if (d_parts[k]) {  // a source that needs no gradient (the input image) has none
        float* d = d_parts[k] + size_t(n) * sizes[k] + part * size_t(group_id);
        for (size_t i = 0; i < part; ++i) d[i] += d_out[i];
      }
      d_out += part;
    }
}

}  // namespace xyolo::train
