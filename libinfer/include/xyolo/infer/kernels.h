// The portable reference kernels every fast path is checked against. Channel-major tensors.
#pragma once

#include <cstdint>
#include <vector>

#include "xyolo/infer/layer.h"

namespace xyolo::infer::kernels {

// The kernel path the layers run: "avx512", "avx2", "neon" or "reference", chosen once from the
// CPU (the environment variable XYOLO_KERNEL=reference|avx2|avx512|neon narrows the choice).
const char* active_kernel();
bool fast_kernels();  // false: every layer runs the reference kernels below
// Tests: run the reference kernels (true) or the chosen fast path again (false).
void use_reference_kernels(bool reference);

// columns[(c*size + i)*size + j][y*out.w + x] = in[c][y*stride - padding + i][x*stride - padding +
// j], zero outside the input: the patches a convolution multiplies (training uses it too).
void im2col(const float* in, Shape in_shape, int size, int stride, int padding, Shape out_shape,
            float* columns);

// out[f][y][x] = sum_{c,i,j} w[f][c][i][j] * in[c][y*stride - padding + i][x*stride - padding + j],
// zero outside the input. `columns` is scratch space (im2col), resized as needed.
void conv2d(const float* in, Shape in_shape, const float* weights, int filters, int size,
            int stride, int padding, float* out, Shape out_shape, std::vector<float>& columns);

// Bit c of packed[(y*w + x)*words + c/64] is set where in[c][y][x] > 0 (Darknet's binarize_cpu).
void pack_signs(const float* in, Shape shape, int words, uint64_t* packed);

// The XNOR convolution on packed signs: out[f][y][x] = sum over taps inside the input of
// (C - 2 * popcount(in_bits ^ w_bits)), i.e. the dot product of the +-1 vectors; padded taps
// contribute 0. weight_bits: [f][i][j][words].
void xnor_conv2d(const uint64_t* packed, Shape in_shape, const uint64_t* weight_bits, int filters,
                 int size, int stride, int padding, int words, float* out, Shape out_shape);

// `in` (C x H x W) zero-padded by `padding` rows above and below and `padding` columns on the left,
// each row `width` wide (>= W + 2 padding; the rest zero): C x (H + 2 padding) x width, starting at
// the returned pointer, the first cache-line boundary in `padded` (so that rows of a multiple of 16
// floats start aligned, and whole-vector loads do not cross cache lines). Only the border is
// zeroed; the interior is copied over.
float* pad_planes(const float* in, Shape s, int padding, int width, std::vector<float>& padded);

// values[i] = 1 / (1 + e^-values[i]) (Darknet's logistic), vectorised: within 1e-6 of the value, or
// 1e-37, of the same with std::exp. The [yolo] layer's activation.
void logistic_in_place(float* values, size_t n);

// The weights [n][c][k][k] regrouped for the fast convolution's filter-vectorised path: blocks of
// kFilterBlock filters, [ceil(n / 16)][c][k][k][16], the last block's missing filters zero. Made
// once, when the weights are loaded.
constexpr int kFilterBlock = 16;
void pack_filter_major(const float* weights, int filters, int channels, int size,
                       std::vector<float>& packed);

// The runtime's fast direct convolution (libinfer/direct_conv.cpp; training's forward uses it too):
// out[f] = act(conv(in, w[f]) * scale[f] + shift[f]) for stride 1. `padded` is scratch for the
// zero-padded input. With `filter_major` (pack_filter_major's copy of the same weights), maps up
// to 16 wide (and, on AVX2, 32 wide and 1x1 layers) run vectorised over filters; otherwise over
// pixels. Either gives the same bits. Runs the variant active_kernel() names.
void conv2d_stride1_fused(const float* in, Shape in_shape, const float* weights, int filters,
                          int size, int padding, const float* scale, const float* shift,
                          Activation activation, float* out, Shape out_shape,
                          std::vector<float>& padded, const float* filter_major = nullptr);

}  // namespace xyolo::infer::kernels
