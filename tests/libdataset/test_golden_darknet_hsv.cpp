// Golden test of the augmentation's colour pass against the original Darknet's distort_image
// (Debian's libdarknet.so, loaded at run time; skipped where the package is absent).
#include <gtest/gtest.h>

#include <random>

#include <opencv2/core.hpp>

#include "xyolo/dataset/augment.h"

#ifdef XYOLO_HAVE_DARKNET_H
#include <darknet.h>
#include <dlfcn.h>

namespace {

// src/image.c exports it; darknet.h does not declare it.
using DistortImage = void (*)(image, float hue, float saturation, float value);

DistortImage darknet_distort_image() {
  static const DistortImage loaded = []() -> DistortImage {
    void* so = dlopen("/usr/lib/darknet/libdarknet.so", RTLD_NOW);
    return so ? reinterpret_cast<DistortImage>(dlsym(so, "distort_image")) : nullptr;
  }();
  return loaded;
}

}  // namespace

TEST(GoldenDarknetHsv, DistortionMatchesDarknetsDistortImage) {
  const DistortImage distort_image = darknet_distort_image();
  if (!distort_image)
    GTEST_SKIP() << "Debian's darknet (/usr/lib/darknet/libdarknet.so) is absent: skipped";
  cv::Mat bgr(64, 64, CV_8UC3);
  cv::randu(bgr, 0, 256);
  bgr.row(0).setTo(cv::Scalar(90, 90, 90));  // grey: no hue
  bgr.row(1).setTo(cv::Scalar(0, 0, 255));   // pure red: the wrap of the hue
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_real_distribution<float> hue(-0.5f, 0.5f), factor(1 / 1.5f, 1.5f);
    const float h = hue(rng), s = factor(rng), v = factor(rng);
    cv::Mat ours = bgr.clone();
    xyolo::dataset::darknet_distort(ours, h, s, v);
    // Darknet's image: float R, G, B planes in [0, 1].
    image im{bgr.cols, bgr.rows, 3, nullptr};
    std::vector<float> data(size_t(3) * bgr.total());
    im.data = data.data();
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        for (int c = 0; c < 3; ++c)
          data[(size_t(c) * bgr.rows + y) * bgr.cols + x] = bgr.at<cv::Vec3b>(y, x)[2 - c] / 255.f;
    distort_image(im, h, s, v);
    int off_by_one = 0;
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        for (int c = 0; c < 3; ++c) {
          const float theirs = data[(size_t(c) * bgr.rows + y) * bgr.cols + x] * 255;
          const float mine = ours.at<cv::Vec3b>(y, x)[2 - c];
          // Darknet keeps floats; ours rounds to 8-bit levels (at most half a level away), and
          // float rounding in between may put a value on the other side of a half.
          ASSERT_NEAR(mine, theirs, 0.5f + 1e-3f)
              << "pixel " << x << "," << y << " channel " << c << " hue " << h << " sat " << s
              << " exposure " << v;
          off_by_one += std::abs(mine - theirs) > 0.5f;
        }
    EXPECT_LE(off_by_one, 4) << "trial " << trial;
  }
}
#else
TEST(GoldenDarknetHsv, DistortionMatchesDarknetsDistortImage) {
  GTEST_SKIP() << "darknet.h (Debian's darknet package) was absent at build time: skipped";
}
#endif
