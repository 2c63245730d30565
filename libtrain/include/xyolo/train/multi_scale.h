// AlexeyAB's multi-scale training (`random=1` in the last [yolo]; train_detector in his
// src/detector.c): every 10 iterations the network trains on another input size, so that it sees
// objects at more scales than the cfg's size gives them.
//
//   const MultiScale scale = multi_scale_of(network);   // off unless the cfg asks
//   if (scale.on()) size = multi_scale_size(scale, seed, iteration, planned);
#pragma once

#include <cstdint>

#include "xyolo/infer/network.h"

namespace xyolo::train {

struct InputSize {
  int width = 0, height = 0;
  bool operator==(const InputSize& o) const { return width == o.width && height == o.height; }
};

struct MultiScale {
  double factor = 0;  // sizes from 1/factor to factor times the cfg's; 0: off
  InputSize cfg;      // the cfg's [net] width and height
  int step = 32;      // [net] resize_step: every size is a multiple of it
  bool on() const { return factor > 0; }
  // AlexeyAB's largest size, round(factor x cfg / step + 1) x step for each side.
  InputSize largest() const;
};

// From the last [yolo]'s `random` (1 means his factor 1.4, another positive value is the factor)
// and [net]'s width, height and resize_step.
MultiScale multi_scale_of(const infer::Network& network);

// The input size of iteration `iteration` (0-based) in a plan of `planned` iterations, the same for
// each block of 10 and drawn per block from the seed alone (a resumed run draws the same sizes).
// His rule: a factor r uniform in [1, factor], inverted on a coin; each side round(r x cfg / step
// + 1) x step (his "+ 1": a 256 cfg trains at 288 when r = 1, from 224 to 384 with factor 1.4);
// a size drawn below 1 that comes out larger than the cfg's is the cfg's. The first block and the
// last 100 iterations train at the largest size (his check that memory suffices, and the rolling
// batch-norm statistics at the end). No side is under one step.
InputSize multi_scale_size(const MultiScale& scale, uint64_t seed, int iteration, int planned);

// What the last 100 iterations (at the largest size) cost beyond `per_iteration`, the pace of
// recent steps whose inputs averaged `mean_pixels`: a step's cost follows its pixels. A budget's
// plan sets it aside, so that the run reaches its plan's end instead of the budget stopping it
// short (before: 871 of 895 planned iterations in 5 minutes).
double final_block_extra_seconds(const MultiScale& scale, double per_iteration, double mean_pixels);

// The size for a drawn factor r, without the first and last blocks' rule (for tests).
InputSize multi_scale_size_for(const MultiScale& scale, double r);

}  // namespace xyolo::train
