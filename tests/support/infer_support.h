// Helpers for the runtime's tests: cfg variants of the project's network and random weights with
// sane batch-norm statistics (Darknet's fresh weights have zero rolling variance and give
// non-finite outputs).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "xyolo/infer/network.h"

namespace xyolo::testing {

// examples/xyolo.cfg with batch=1 (and, when float_variant, every xnor=1 removed).
std::string xyolo_cfg_text(bool float_variant);

// Fills every parameter: weights ~ N(0, sqrt(2 / fan_in)) (Darknet's init), biases ~ U(-.1, .1),
// scales ~ U(.5, 1.5), rolling means ~ U(-.2, .2), rolling variances ~ U(.5, 2).
void randomize(infer::Network& net, uint64_t seed);

// n values ~ U(lo, hi) from rng.
std::vector<float> random_vector(size_t n, std::mt19937& rng, float lo = -1, float hi = 1);

// A deterministic RGB input in [0, 1], C x H x W.
std::vector<float> random_image(infer::Shape shape, uint64_t seed);

// Largest |a - b| / (abs + rel * |b|) over the arrays, and where: > 1 fails.
struct Mismatch {
  double worst = 0;
  size_t index = 0;
  float ours = 0, reference = 0;
};
Mismatch compare(const float* ours, const float* reference, size_t n, double abs, double rel);

}  // namespace xyolo::testing
