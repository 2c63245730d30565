#include "xyolo/dataset/anchors.h"

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>

namespace xyolo::dataset {

double shape_iou(BoxSize a, BoxSize b) {
  const double inter = std::min(a.w, b.w) * std::min(a.h, b.h);
  return inter / (a.w * a.h + b.w * b.h - inter);
}

namespace {

size_t nearest(BoxSize box, const std::vector<BoxSize>& centres) {
  size_t best = 0;
  double best_iou = -1;
  for (size_t c = 0; c < centres.size(); ++c) {
    const double iou = shape_iou(box, centres[c]);
    if (iou > best_iou) best_iou = iou, best = c;
  }
  return best;
}

double average_iou(const std::vector<BoxSize>& sizes, const std::vector<BoxSize>& centres) {
  double total = 0;
  for (const BoxSize& s : sizes) total += shape_iou(s, centres[nearest(s, centres)]);
  return total / double(sizes.size());
}

// k-means++: each next centre drawn with probability proportional to its distance (1 - IoU) to
// the nearest centre so far.
std::vector<BoxSize> seed_centres(const std::vector<BoxSize>& sizes, int k, std::mt19937_64& rng) {
  std::vector<BoxSize> centres{sizes[rng() % sizes.size()]};
  std::vector<double> distance(sizes.size());
  while (int(centres.size()) < k) {
    double total = 0;
    for (size_t i = 0; i < sizes.size(); ++i)
      total += distance[i] = 1 - shape_iou(sizes[i], centres[nearest(sizes[i], centres)]);
    double pick = std::uniform_real_distribution<double>(0, total)(rng);
    size_t chosen = 0;
    while (chosen + 1 < sizes.size() && (pick -= distance[chosen]) > 0) ++chosen;
    centres.push_back(sizes[chosen]);
  }
  return centres;
}

std::vector<BoxSize> lloyd(const std::vector<BoxSize>& sizes, std::vector<BoxSize> centres) {
  std::vector<size_t> assigned(sizes.size(), std::numeric_limits<size_t>::max());
  for (int round = 0; round < 1000; ++round) {
    bool changed = false;
    for (size_t i = 0; i < sizes.size(); ++i) {
      const size_t c = nearest(sizes[i], centres);
      changed |= c != assigned[i];
      assigned[i] = c;
    }
    if (!changed) break;
    std::vector<BoxSize> sum(centres.size());
    std::vector<int> count(centres.size(), 0);
    for (size_t i = 0; i < sizes.size(); ++i) {
      sum[assigned[i]].w += sizes[i].w, sum[assigned[i]].h += sizes[i].h;
      ++count[assigned[i]];
    }
    for (size_t c = 0; c < centres.size(); ++c)
      if (count[c]) centres[c] = {sum[c].w / count[c], sum[c].h / count[c]};
  }
  return centres;
}

}  // namespace

Anchors kmeans_anchors(const std::vector<BoxSize>& sizes, int k, uint64_t seed, int restarts) {
  if (k < 1 || sizes.size() < size_t(k))
    throw std::invalid_argument("k-means needs at least " + std::to_string(k) + " boxes, got " +
                                std::to_string(sizes.size()));
  for (const BoxSize& s : sizes)
    if (!(s.w > 0 && s.h > 0)) throw std::invalid_argument("a box has no area");
  std::mt19937_64 rng(seed);
  Anchors best;
  best.average_iou = -1;
  for (int r = 0; r < std::max(1, restarts); ++r) {
    std::vector<BoxSize> centres = lloyd(sizes, seed_centres(sizes, k, rng));
    const double iou = average_iou(sizes, centres);
    if (iou > best.average_iou) best = {centres, iou};
  }
  std::sort(best.anchors.begin(), best.anchors.end(),
            [](BoxSize a, BoxSize b) { return a.w * a.h < b.w * b.h; });
  return best;
}

}  // namespace xyolo::dataset
