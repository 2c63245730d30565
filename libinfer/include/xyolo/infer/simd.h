// GCC vector types and the two register helpers that libinfer's direct convolution and libtrain's
// weight gradient share. Header-only and inlined: each user compiles them for its own targets
// (AVX-512, AVX2, NEON), so nothing here may be called across a non-inlined boundary.
#pragma once

#include <cstddef>
#include <cstring>
#include <utility>

namespace xyolo::infer::simd {

typedef float Vec16 __attribute__((vector_size(16 * sizeof(float))));
typedef float Vec8 __attribute__((vector_size(8 * sizeof(float))));
typedef float Vec4 __attribute__((vector_size(4 * sizeof(float))));

// V's lanes from p, at any alignment.
template <typename V>
__attribute__((always_inline)) inline V load(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Lanes S.. of v followed by the first S lanes of next: the input S pixels on from v, made in a
// register from two vectors already loaded (I: 0 .. lanes - 1).
template <int S, typename V, size_t... I>
__attribute__((always_inline)) inline V shifted(V v, V next, std::index_sequence<I...>) {
  return __builtin_shufflevector(v, next, (int(I) + S)...);
}

}  // namespace xyolo::infer::simd
