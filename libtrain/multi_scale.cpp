#include "xyolo/train/multi_scale.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace xyolo::train {

namespace {

int rounded_side(double r, int side, int step) {
  return std::max(step, int(std::lround(r * side / step + 1)) * step);
}

}  // namespace

InputSize MultiScale::largest() const {
  return {rounded_side(factor, cfg.width, step), rounded_side(factor, cfg.height, step)};
}

MultiScale multi_scale_of(const infer::Network& network) {
  MultiScale scale;
  scale.cfg = {network.options().width, network.options().height};
  scale.step = network.options().resize_step;
  for (const auto& layer : network.layers())  // the last [yolo]'s, as his train_detector reads
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get()))
      scale.factor = yolo->random == 1 ? 1.4 : yolo->random;
  return scale;
}

InputSize multi_scale_size_for(const MultiScale& scale, double r) {
  InputSize size{rounded_side(r, scale.cfg.width, scale.step),
                 rounded_side(r, scale.cfg.height, scale.step)};
  if (r < 1 && (size.width > scale.cfg.width || size.height > scale.cfg.height)) size = scale.cfg;
  return size;
}

constexpr int kFinalIterations = 100;  // at the largest size

InputSize multi_scale_size(const MultiScale& scale, uint64_t seed, int iteration, int planned) {
  if (!scale.on()) return scale.cfg;
  const int block = iteration / 10;
  if (block == 0 || (planned > 0 && block * 10 > planned - kFinalIterations))
    return scale.largest();
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + uint64_t(block));
  double r = std::uniform_real_distribution<double>(1, std::max(1.0, scale.factor))(rng);
  if (rng() % 2) r = 1 / r;
  return multi_scale_size_for(scale, r);
}

double final_block_extra_seconds(const MultiScale& scale, double per_iteration,
                                 double mean_pixels) {
  if (!scale.on() || !(mean_pixels > 0)) return 0;
  const double largest = double(scale.largest().width) * scale.largest().height;
  return kFinalIterations * per_iteration * std::max(0.0, largest / mean_pixels - 1);
}

}  // namespace xyolo::train
