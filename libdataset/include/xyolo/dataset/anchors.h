// Anchor boxes for a dataset: k-means over box sizes with 1 - IoU as the distance (YOLOv2's rule,
// what AlexeyAB's `detector calc_anchors` computes), boxes compared as if sharing a centre.
#pragma once

#include <cstdint>
#include <vector>

namespace xyolo::dataset {

struct BoxSize {
  double w = 0, h = 0;
};

struct Anchors {
  std::vector<BoxSize> anchors;  // sorted by area, smallest first (Darknet's mask order)
  double average_iou = 0;        // mean over boxes of the IoU with their nearest anchor
};

// k-means++ seeding then Lloyd iterations to a fixed point, `restarts` times from seeded starts
// (mt19937_64), keeping the highest average IoU. Throws std::invalid_argument when there are fewer
// boxes than k or a size is not positive.
Anchors kmeans_anchors(const std::vector<BoxSize>& sizes, int k, uint64_t seed = 1,
                       int restarts = 10);

// IoU of two boxes of these sizes with the same centre.
double shape_iou(BoxSize a, BoxSize b);

}  // namespace xyolo::dataset
