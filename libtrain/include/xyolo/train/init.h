// Where a network's first weights come from: Darknet's initialisation, or last year's model.
#pragma once

#include <cstdint>
#include <string>

#include "xyolo/infer/network.h"

namespace xyolo::train {

// As Darknet's make_convolutional_layer: weights ~ sqrt(2 / fan_in) * N(0, 1), biases 0,
// batch-norm scales 1, rolling mean and variance 0. Seeded (mt19937_64), so runs repeat.
void initialize_like_darknet(infer::Network& network, uint64_t seed);

struct InitFromReport {
  int loaded = 0;         // convolutions whose shapes matched and were copied
  int reinitialized = 0;  // convolutions left as initialised (shape differs or no counterpart)
  std::string
      description;  // "loaded 11 of 13 convolutions; kept fresh: 15 (35x64 vs 21x64), 22 (...)"
};

// Copies every convolution of `old_network` whose position, filter count, input channels, size and
// batch-norm flag match `network`'s (a .weights file holds no shapes: the old cfg says where each
// layer's values are). The others keep their values, e.g. the YOLO heads when the classes change.
InitFromReport init_from(infer::Network& network, const infer::Network& old_network);

// Copies every parameter (weights, biases, scales, rolling statistics) of `from` into `to`, which
// must have the same layers, and re-derives `to`'s inference values.
void copy_parameters(const infer::Network& from, infer::Network& to);

}  // namespace xyolo::train
