#include "xyolo/train/xnor.h"

#include <cmath>

namespace xyolo::train {

void binarize_input(std::vector<float>& binary_input, const float* x, size_t n) {
  binary_input.resize(n);
  for (size_t i = 0; i < n; ++i) binary_input[i] = x[i] > 0 ? 1.f : -1.f;
}

void binarize_weights(std::vector<float>& binary_weights, const std::vector<float>& weights,
                      int filters) {
  binary_weights.resize(weights.size());
  const size_t per_filter = weights.size() / size_t(filters);
  for (int f = 0; f < filters; ++f) {
    double total = 0;
    for (size_t k = 0; k < per_filter; ++k) total += std::fabs(weights[f * per_filter + k]);
    const float mean = float(total / double(per_filter));
    for (size_t k = 0; k < per_filter; ++k)
      binary_weights[f * per_filter + k] = weights[f * per_filter + k] > 0 ? mean : -mean;
  }
}

void xnor_conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* x,
                          const std::vector<float>& binary_input,
                          const std::vector<float>& binary_weights, const ConvShape& s,
                          std::vector<float>& columns) {
  const size_t in_count = size_t(s.batch) * s.in.size();
  std::vector<float> d_binary(d_in ? in_count : 0, 0.f);
  conv2d_backward(d_in ? d_binary.data() : nullptr, d_weights, d_out, binary_input.data(),
                  binary_weights.data(), s, columns);
  if (!d_in) return;
  for (size_t i = 0; i < in_count; ++i)
    if (std::fabs(x[i]) < 1) d_in[i] += d_binary[i];  // straight through, clipped as hardtanh
}

void xnor_conv2d_backward(float* d_in, float* d_weights, const float* d_out, const float* x,
                          const std::vector<float>& binary_input,
                          const std::vector<float>& binary_weights, const ConvShape& s,
                          Workspace& ws) {
  const size_t in_count = size_t(s.batch) * s.in.size();
  if (d_in) ws.binary_gradient.assign(in_count, 0.f);
  conv2d_backward_fast(d_in ? ws.binary_gradient.data() : nullptr, d_weights, d_out,
                       binary_input.data(), binary_weights.data(), s, ws);
  if (!d_in) return;
  const float* d_binary = ws.binary_gradient.data();
#pragma omp parallel for schedule(static)
  for (size_t i = 0; i < in_count; ++i)
    if (std::fabs(x[i]) < 1) d_in[i] += d_binary[i];  // straight through, clipped as hardtanh
}

}  // namespace xyolo::train
