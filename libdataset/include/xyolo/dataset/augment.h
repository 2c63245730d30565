// One augmentation pipeline for offline copies and the trainer's online batches: an image with its
// boxes in, a network-sized image with its boxes out, driven by a seeded generator (same seed, same
// output) and a config whose every parameter has a documented meaning, range and default
// (schemas/augment-config.schema.json).
//
//   AugmentConfig config = read_augment_config("augment.yaml");   // or AugmentConfig{}
//   std::mt19937_64 rng(seed);
//   Sample out = augment({image, boxes}, config, rng);
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/labels.h"

namespace xyolo::dataset {

enum class Placement { kStretch, kLetterbox, kDarknet };

struct AugmentConfig {
  struct Output {
    int width = 256, height = 256;
    Placement placement = Placement::kStretch;  // the paper's (AlexeyAB's default)
  } output;
  struct Geometric {
    double jitter = 0.3;  // xyolo.cfg's last [yolo] jitter
    double flip = 0.5;    // probability
    double min_scale = 1, max_scale = 1;
    double min_visible = 0.3;  // boxes keeping less of their area are dropped
    // AlexeyAB's [yolo] resize: scale jitter from 1/resize to resize (< 1: zoom out only); 1: off
    double resize = 1;
  } geometric;
  struct Photometric {
    double hue = 0.1, saturation = 1.5, exposure = 1.5;  // Darknet's [net] semantics
    double brightness = 0, contrast = 0, noise = 0;
  } photometric;
  struct MotionBlur {
    double probability = 0.3;
    int min_length = 3, max_length = 9;
    double gaussian_probability = 0.1, max_sigma = 1.5;
  } motion_blur;
  struct Shadows {
    double probability = 0.3;
    int max_count = 2;
    double min_strength = 0.3, max_strength = 0.6, softness = 0.05;
  } shadows;
  struct Sunlight {
    double probability = 0.2;
    int max_count = 2;
    double min_gain = 0.3, max_gain = 0.8, warmth = 0.15, min_size = 0.1, max_size = 0.35;
  } sunlight;
  struct Mosaic {
    double probability = 0;  // of a training batch made of mosaics (AlexeyAB's mosaic=1: 0.5)
  } mosaic;

  // Every effect at probability 1 and its default strength (benchmarks, previews).
  static AugmentConfig all_effects();
  // Only the geometric part (no colour change), for tests of box placement.
  AugmentConfig geometric_only() const;
  // Throws std::invalid_argument naming the parameter for values outside their ranges.
  void validate() const;
};

// Reads a YAML config; throws InputError naming the file and line of an unknown key, a value of
// the wrong type or outside its range.
AugmentConfig read_augment_config(const std::string& path);
AugmentConfig parse_augment_config(const std::string& text, const std::string& file);

struct Sample {
  cv::Mat image;  // BGR, 8-bit
  std::vector<LabelBox> boxes;
};

struct AugmentCounts {
  int boxes_in = 0, boxes_out = 0;
  int dropped_invisible = 0;  // less than min_visible of the area left in the image
  int dropped_tiny = 0;       // under 1 px wide or high at network size

  AugmentCounts& operator+=(const AugmentCounts& o) {
    boxes_in += o.boxes_in, boxes_out += o.boxes_out;
    dropped_invisible += o.dropped_invisible, dropped_tiny += o.dropped_tiny;
    return *this;
  }
  bool operator==(const AugmentCounts& o) const {
    return boxes_in == o.boxes_in && boxes_out == o.boxes_out &&
           dropped_invisible == o.dropped_invisible && dropped_tiny == o.dropped_tiny;
  }
};

// mean_colour: the fill for area outside the source (AlexeyAB fills with cv::mean of the image);
// pass a cached one to save its computation.
Sample augment(const Sample& in, const AugmentConfig& config, std::mt19937_64& rng,
               AugmentCounts* counts = nullptr, const cv::Scalar* mean_colour = nullptr);

// The same augmentation (same draws, same pixels) written straight into the network's input:
// 3 float planes R, G, B of output.width x output.height, each value augment()'s 8-bit level / 255.
// The loader's path: no 8-bit image, no conversion after. Returns the boxes.
std::vector<LabelBox> augment_into(const Sample& in, const AugmentConfig& config,
                                   std::mt19937_64& rng, float* rgb_planes,
                                   AugmentCounts* counts = nullptr,
                                   const cv::Scalar* mean_colour = nullptr);

// AlexeyAB's mosaic (mosaic=1): four samples, each augmented to the full output with its own
// draws as augment_into does, joined at a cut drawn first (20-80% of each side). Quadrant k
// (top-left, top-right, bottom-left, bottom-right) shows the part of sample k that lies towards
// the cut: the top-left quadrant holds sample 0's bottom-right part, moved inwards past any fill
// the jitter crop left at its edges. Boxes move with their pixels and are clipped to their
// quadrant; those under 1 px or under min_visible of their area are dropped, as in augment().
// Unlike AlexeyAB, the jitter crop is not pushed towards the corner for every second image.
// `cut` receives the point where the quadrants meet.
std::vector<LabelBox> mosaic_into(const Sample* const samples[4], const cv::Scalar* const means[4],
                                  const AugmentConfig& config, std::mt19937_64& rng,
                                  float* rgb_planes, AugmentCounts* counts = nullptr,
                                  cv::Point* cut = nullptr);

// Darknet's distort_image on an 8-bit BGR image: hue turned by `hue` (a fraction of the circle,
// wrapping), saturation and value multiplied, clamped, rounded. The colour pass of augment() runs
// the same arithmetic.
void darknet_distort(cv::Mat& bgr, double hue, double saturation, double exposure);

// Camera motion during the exposure: a line kernel `length` pixels long at `angle` (radians from
// the x axis), reflected at the borders. Augmentation and the mesh scenes both blur this way.
void line_motion_blur(cv::Mat& image, int length, double angle);

// The generator of image `image`'s copy `copy`: its own per (image, copy), so that threads and
// order do not change what `xyolo augment` writes.
inline std::mt19937_64 augmentation_rng(uint64_t seed, size_t image, int copy) {
  return std::mt19937_64(seed * 1000003u + image * 131u + uint64_t(copy));
}

// A picture of what augmentation does to a dataset: `rows` train images spread over the list,
// each as it is (resized to the output size), then `columns - 1` augmented versions, with their
// boxes drawn, from augmentation_rng(seed, image, copy): the same seed gives the same picture.
// With mosaics on (mosaic.probability > 0) the last column is a mosaic of the image and three
// others, as the trainer makes them; `xyolo augment`'s copies are single images.
cv::Mat augmentation_preview(const LoadedDataset& dataset, const AugmentConfig& config, int rows,
                             int columns, uint64_t seed);

}  // namespace xyolo::dataset
