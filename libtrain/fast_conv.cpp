#pragma GCC diagnostic ignored "-Wpsabi"  // vectors never cross a non-inlined call

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

#include <dnnl.h>

#include "onednn_conv.h"
#include "xyolo/infer/kernels.h"
#include "xyolo/infer/simd.h"
#include "xyolo/train/fast_kernels.h"

namespace xyolo::train {

namespace {

std::vector<float>& slot(std::vector<std::vector<float>>& slots, size_t size) {
  const size_t t = size_t(omp_get_thread_num());
  std::vector<float>& v = slots[t];
  if (v.size() < size) v.resize(size);
  return v;
}

void prepare_slots(std::vector<std::vector<float>>& slots) {
  const size_t threads = size_t(omp_get_max_threads());
  if (slots.size() < threads) slots.resize(threads);
}

// Row-major C = alpha op(A) op(B) + beta C with oneDNN's sgemm (sequential inside our parallel
// loops: oneDNN does not nest its OpenMP regions).
void sgemm(char ta, char tb, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
           float beta, float* c, int ldc) {
  dnnl_sgemm(ta, tb, m, n, k, 1.f, a, lda, b, ldb, beta, c, ldc);
}

// dW[f][c][i][j] += sum_{y,x} d_out[f][y][x] * padded[c][y + i][x + j] for one image, stride 1,
// on the zero-padded input (row stride pw): for 3x3 kernels one pass over a row pair gives the
// three taps of two filters at once (6 multiply-adds per 5 loads; the pass per tap and filter it
// replaced did 1 per 2 and took 2.2x as long on xYOLO's first layer).
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void
direct_weight_gradient(const float* d_out, const float* padded, int channels, int pw, Shape o,
                       int size, double* dw) {
  const int filters = o.c, w = o.w;
  for (int c = 0; c < channels; ++c)
    for (int i = 0; i < size; ++i)
      for (int y = 0; y < o.h; ++y) {
        const float* row = padded + (size_t(c) * (o.h + size - 1) + y + i) * pw;
        int f = 0;
        if (size == 3)
          for (; f + 1 < filters; f += 2) {
            const float* g0 = d_out + (size_t(f) * o.h + y) * w;
            const float* g1 = g0 + size_t(o.h) * w;
            float a0 = 0, a1 = 0, a2 = 0, b0 = 0, b1 = 0, b2 = 0;
#pragma omp simd reduction(+ : a0, a1, a2, b0, b1, b2)
            for (int x = 0; x < w; ++x) {
              const float p0 = row[x], p1 = row[x + 1], p2 = row[x + 2];
              a0 += g0[x] * p0, a1 += g0[x] * p1, a2 += g0[x] * p2;
              b0 += g1[x] * p0, b1 += g1[x] * p1, b2 += g1[x] * p2;
            }
            double* d0 = dw + ((size_t(f) * channels + c) * 3 + i) * 3;
            double* d1 = dw + ((size_t(f + 1) * channels + c) * 3 + i) * 3;
            d0[0] += a0, d0[1] += a1, d0[2] += a2, d1[0] += b0, d1[1] += b1, d1[2] += b2;
          }
        for (; f < filters; ++f) {
          const float* g = d_out + (size_t(f) * o.h + y) * w;
          for (int j = 0; j < size; ++j) {
            float sum = 0;
#pragma omp simd reduction(+ : sum)
            for (int x = 0; x < w; ++x) sum += g[x] * row[x + j];
            dw[((size_t(f) * channels + c) * size + i) * size + j] += sum;
          }
        }
      }
}

// The same gradient for 3x3 kernels with F filters' accumulators held in vector registers over
// the whole image (F x 9 vectors), reduced once per channel: the loop above reduces its six sums
// across lanes after every row, which on xYOLO's first layer (rows of 256) cost more than the
// multiply-adds. Needs o.w % B == 0 (xYOLO's 256, 128 and 64 px layers).
using infer::simd::Vec16, infer::simd::Vec8, infer::simd::load, infer::simd::shifted;

// With Shift, each kernel row's two vectors are loaded once and the taps 1 and 2 made from them
// in registers (AVX-512): loading each tap made every load cross a cache line, and the loads bound
// the pass. It reads a vector past a row's last pixel: the rows are padded for it (pad_input).
template <typename V, int F, bool Shift>
__attribute__((always_inline)) inline void weight_gradient_3x3(const float* d_out,
                                                               const float* padded, int channels,
                                                               int pw, Shape o, double* dw) {
  constexpr int B = sizeof(V) / sizeof(float);
  const int ph = o.h + 2;
  for (int f0 = 0; f0 < o.c; f0 += F)
    for (int c = 0; c < channels; ++c) {
      V acc[F][3][3] = {};
      for (int y = 0; y < o.h; ++y)
        for (int x0 = 0; x0 < o.w; x0 += B) {
          V g[F];
          for (int f = 0; f < F; ++f) g[f] = load<V>(d_out + (size_t(f0 + f) * o.h + y) * o.w + x0);
          for (int i = 0; i < 3; ++i) {
            const float* row = padded + (size_t(c) * ph + y + i) * pw + x0;
            V p0, p1, p2;
            if constexpr (Shift) {
              const V next = load<V>(row + B);
              p0 = load<V>(row);
              p1 = shifted<1>(p0, next, std::make_index_sequence<B>());
              p2 = shifted<2>(p0, next, std::make_index_sequence<B>());
            } else {
              p0 = load<V>(row), p1 = load<V>(row + 1), p2 = load<V>(row + 2);
            }
            for (int f = 0; f < F; ++f)
              acc[f][i][0] += g[f] * p0, acc[f][i][1] += g[f] * p1, acc[f][i][2] += g[f] * p2;
          }
        }
      for (int f = 0; f < F; ++f)
        for (int t = 0; t < 9; ++t) {
          float lanes[B];
          std::memcpy(lanes, &acc[f][t / 3][t % 3], sizeof lanes);
          double sum = 0;
          for (float v : lanes) sum += v;
          dw[(size_t(f0 + f) * channels + c) * 9 + t] += sum;
        }
    }
}

// 2 filters x 9 taps + 2 gradient + 3 input vectors = 23 of AVX-512's 32 registers; AVX2's 16
// hold one filter's 9 + 4.
__attribute__((target("avx512f,fma"))) void weight_gradient_3x3_avx512(const float* d_out,
                                                                       const float* padded,
                                                                       int channels, int pw,
                                                                       Shape o, double* dw) {
  weight_gradient_3x3<Vec16, 2, true>(d_out, padded, channels, pw, o, dw);
}
__attribute__((target("avx2,fma"))) void weight_gradient_3x3_avx2(const float* d_out,
                                                                  const float* padded, int channels,
                                                                  int pw, Shape o, double* dw) {
  weight_gradient_3x3<Vec8, 1, false>(d_out, padded, channels, pw, o, dw);
}

void weight_gradient(const float* d_out, const float* padded, int channels, int pw, Shape o,
                     int size, double* dw) {
  static const bool avx512 = __builtin_cpu_supports("avx512f"),
                    avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (size == 3 && avx512 && o.w % 16 == 0 && o.c % 2 == 0)
    return weight_gradient_3x3_avx512(d_out, padded, channels, pw, o, dw);
  if (size == 3 && avx2 && o.w % 8 == 0)
    return weight_gradient_3x3_avx2(d_out, padded, channels, pw, o, dw);
  direct_weight_gradient(d_out, padded, channels, pw, o, size, dw);
}

// The input zero-padded by `padding` on every side, with rows a multiple of 16 floats (aligned,
// as pad_planes starts them) and at least 16 zeros past the last pixel, for the shifted rows'
// read past the row (weight_gradient_3x3): channels x (h + 2p) x pw at the returned pointer.
const float* pad_input(const float* in, Shape s, int padding, std::vector<float>& padded, int& pw) {
  pw = (std::max(s.w + 2 * padding, s.w + 16) + 15) / 16 * 16;
  return infer::kernels::pad_planes(in, s, padding, pw, padded);
}

OnednnConvolution& onednn_for(const ConvShape& s, Workspace& ws) {
  const std::array<int, 10> key = {s.batch, s.in.c,  s.in.h, s.in.w,   s.out.c,
                                   s.out.h, s.out.w, s.size, s.stride, s.padding};
  std::shared_ptr<OnednnConvolution>& slot = ws.onednn[key];
  if (!slot) slot = std::make_shared<OnednnConvolution>(s);
  return *slot;
}

std::atomic<bool>& onednn_enabled() {
  static std::atomic<bool> enabled = [] {
    const char* choice = std::getenv("XYOLO_TRAIN_ONEDNN");
    return !(choice && std::string(choice) == "0");
  }();
  return enabled;
}

// The direct path's backward; gradient_of(n) gives image n's dL/d output (valid until the next
// call on the same thread). Input gradient: the convolution of that with the flipped, transposed
// weights (stride 1, odd size, same padding) by the direct forward, then added to d_in.
template <typename GradientOf>
void direct_backward(float* d_in, float* d_weights, const float* in, const float* weights,
                     const ConvShape& s, Workspace& ws, GradientOf gradient_of) {
  const int filters = s.out.c, threads = omp_get_max_threads();
  const size_t nw = size_t(filters) * s.patch();
  prepare_slots(ws.per_thread);
  prepare_slots(ws.gradients);
  prepare_slots(ws.image_gradient);
  prepare_slots(ws.input_gradient_slots);
  if (d_in) {
    ws.transposed.resize(nw);
    const int taps = s.size * s.size;
    for (int f = 0; f < filters; ++f)
      for (int c = 0; c < s.in.c; ++c)
        for (int t = 0; t < taps; ++t)
          ws.transposed[(size_t(c) * filters + f) * taps + (taps - 1 - t)] =
              weights[(size_t(f) * s.in.c + c) * taps + t];
  }
  std::vector<std::vector<double>> partial(size_t(threads), std::vector<double>(nw, 0.0));
  const std::vector<float> ones(size_t(s.in.c), 1.f), zeros(size_t(s.in.c), 0.f);
  const Shape d_out_shape{filters, s.out.h, s.out.w};
#pragma omp parallel for schedule(static)
  for (int n = 0; n < s.batch; ++n) {
    const size_t t = size_t(omp_get_thread_num());
    const float* g = gradient_of(n);
    std::vector<float>& padded = ws.gradients[t];
    int pw = 0;
    const float* planes = pad_input(in + size_t(n) * s.in.size(), s.in, s.padding, padded, pw);
    weight_gradient(g, planes, s.in.c, pw, s.out, s.size, partial[t].data());
    if (!d_in) continue;
    std::vector<float>& dx = ws.input_gradient_slots[t];
    dx.resize(s.in.size());
    infer::kernels::conv2d_stride1_fused(
        g, d_out_shape, ws.transposed.data(), s.in.c, s.size, s.padding, ones.data(), zeros.data(),
        infer::Activation::kLinear, dx.data(), s.in, slot(ws.per_thread, 0));
    float* target = d_in + size_t(n) * s.in.size();
    for (size_t i = 0; i < s.in.size(); ++i) target[i] += dx[i];
  }
  for (const auto& p : partial)
    for (size_t i = 0; i < nw; ++i) d_weights[i] += float(p[i]);
}

}  // namespace

void use_onednn_convolutions(bool enabled) {
  onednn_enabled() = enabled;
}

void set_training_threads(int threads) {
  if (threads > 0) omp_set_num_threads(threads);
}

ConvPath conv_path(const ConvShape& s) {
  // Measured (bench_train, docs/benchmarks.md): direct wins while the input has few channels and a
  // large plane; GEMM once im2col's copies are small against the multiply.
  if (s.stride == 1 && s.in.c <= 4 && s.size % 2 == 1 && s.padding == s.size / 2)
    return ConvPath::kDirect;
  return onednn_enabled() ? ConvPath::kOnednn : ConvPath::kGemm;
}

void conv2d_forward_fast(float* out, const float* in, const float* weights, const ConvShape& s,
                         Workspace& ws, std::vector<double>* moments) {
  prepare_slots(ws.per_thread);
  const int spatial = s.out.h * s.out.w, k = s.patch(), filters = s.out.c;
  if (moments) moments->clear();
  if (conv_path(s) == ConvPath::kOnednn) return onednn_for(s, ws).forward(out, in, weights);
  if (conv_path(s) == ConvPath::kDirect) {
    const std::vector<float> ones(size_t(filters), 1.f), zeros(size_t(filters), 0.f);
    const size_t count = size_t(2) * filters;
    std::vector<double> partial(moments ? size_t(omp_get_max_threads()) * count : 0, 0.0);
#pragma omp parallel for schedule(static)
    for (int n = 0; n < s.batch; ++n) {
      float* y = out + size_t(n) * s.out.size();
      infer::kernels::conv2d_stride1_fused(
          in + size_t(n) * s.in.size(), s.in, weights, filters, s.size, s.padding, ones.data(),
          zeros.data(), infer::Activation::kLinear, y, s.out, slot(ws.per_thread, 0));
      // While the image is in cache: saves batch-norm a pass over the batch from memory.
      if (moments)
        add_channel_moments(y, filters, spatial,
                            partial.data() + size_t(omp_get_thread_num()) * count);
    }
    if (moments) {
      moments->assign(count, 0.0);
      for (size_t i = 0; i < partial.size(); ++i) (*moments)[i % count] += partial[i];
    }
    return;
  }
#pragma omp parallel for schedule(static)
  for (int n = 0; n < s.batch; ++n) {
    std::vector<float>& columns = slot(ws.per_thread, size_t(k) * spatial);
    infer::kernels::im2col(in + size_t(n) * s.in.size(), s.in, s.size, s.stride, s.padding, s.out,
                           columns.data());
    sgemm('N', 'N', filters, spatial, k, weights, k, columns.data(), spatial, 0.f,
          out + size_t(n) * s.out.size(), spatial);
  }
}

void conv2d_backward_fast(float* d_in, float* d_weights, const float* d_out, const float* in,
                          const float* weights, const ConvShape& s, Workspace& ws) {
  prepare_slots(ws.per_thread);
  prepare_slots(ws.gradients);
  const int spatial = s.out.h * s.out.w, k = s.patch(), filters = s.out.c;
  const size_t nw = size_t(filters) * k;
  const int threads = omp_get_max_threads();
  if (conv_path(s) == ConvPath::kOnednn)
    return onednn_for(s, ws).backward(d_in, d_weights, d_out, in, weights);
  if (conv_path(s) == ConvPath::kDirect)
    return direct_backward(d_in, d_weights, in, weights, s, ws,
                           [&](int n) { return d_out + size_t(n) * s.out.size(); });
  for (int t = 0; t < threads; ++t) {
    std::vector<float>& g = ws.gradients[size_t(t)];
    g.assign(nw, 0.f);
  }
#pragma omp parallel
  {
    const int t = omp_get_thread_num();
    std::vector<float>& columns = slot(ws.per_thread, size_t(k) * spatial);
    float* dw = ws.gradients[size_t(t)].data();
#pragma omp for schedule(static)
    for (int n = 0; n < s.batch; ++n) {
      const float* g = d_out + size_t(n) * s.out.size();
      infer::kernels::im2col(in + size_t(n) * s.in.size(), s.in, s.size, s.stride, s.padding, s.out,
                             columns.data());
      sgemm('N', 'T', filters, k, spatial, g, spatial, columns.data(), spatial, 1.f, dw, k);
      if (!d_in) continue;
      sgemm('T', 'N', k, spatial, filters, weights, k, g, spatial, 0.f, columns.data(), spatial);
      col2im_add(columns.data(), s.in, s.size, s.stride, s.padding, s.out,
                 d_in + size_t(n) * s.in.size());
    }
  }
  for (int t = 0; t < threads; ++t)
    for (size_t i = 0; i < nw; ++i) d_weights[i] += ws.gradients[size_t(t)][i];
}

void conv2d_backward_fast(float* d_in, float* d_weights, const BatchnormGradient& d_out,
                          const float* in, const float* weights, const ConvShape& s,
                          Workspace& ws) {
  if (conv_path(s) == ConvPath::kDirect) {
    return direct_backward(d_in, d_weights, in, weights, s, ws, [&](int n) {
      std::vector<float>& g = ws.image_gradient[size_t(omp_get_thread_num())];
      g.resize(s.out.size());
      d_out.image(n, g.data());
      return static_cast<const float*>(g.data());
    });
  }
  ws.output_gradient.resize(size_t(s.batch) * s.out.size());
  d_out.all(ws.output_gradient.data(), s.batch);
  conv2d_backward_fast(d_in, d_weights, ws.output_gradient.data(), in, weights, s, ws);
}

}  // namespace xyolo::train
