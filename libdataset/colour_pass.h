// The augmentation's colour effects, drawn per image into a ColourPlan and applied in one pass
// over the pixels (in float, row by row): shadows and sunlight, Darknet's HSV distortion,
// brightness/contrast and sensor noise, clamped and rounded to 8-bit levels once at the end.
//
// One pass replaced an OpenCV call chain (8-bit HSV round trip, LUT, float copy, multiply, merge,
// add, scaleAdd, two conversions, then the loader's split and float conversion): see
// docs/benchmarks.md, issue 3. The 8-bit HSV round trip also quantised hue to 180 levels; this
// computes Darknet's float distort_image.
#pragma once

#include <opencv2/core.hpp>

namespace xyolo::dataset {

struct ColourPlan {
  cv::Mat keep;   // CV_32F, image-sized: the shadows' multiplier of every channel; empty: none
  cv::Mat light;  // CV_32F, image-sized: the sunlight's amount; empty: none
  float warmth[3] = {255, 255, 255};  // the light's B, G, R (in 8-bit units per unit of `light`)
  bool hsv = false;  // Darknet's distort_image: hue turned by `hue` (fraction of the circle)
  float hue = 0, saturation = 1, exposure = 1;
  float gain = 1, shift = 0;  // brightness/contrast: v' = (v - 127.5) x gain + 127.5 + shift
  cv::Mat noise[3];  // CV_32F, image-sized windows of the noise tile per B, G, R; empty: none
  float noise_scale = 0;
};

// bgr: 8-bit BGR. Writes an 8-bit BGR image of the same size.
void apply_colour(const cv::Mat& bgr, const ColourPlan& plan, cv::Mat& out);
// Writes 3 float planes R, G, B in [0, 1]: exactly out / 255 of the 8-bit version (the same
// levels), the network's input layout.
void apply_colour(const cv::Mat& bgr, const ColourPlan& plan, float* rgb_planes);

}  // namespace xyolo::dataset
