// A sphere's box from its analytic silhouette, and a box's distance from the image's border: the
// references of the scene tests (test_scene.cpp, test_real_frames.cpp).
#pragma once

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "xyolo/dataset/raster.h"

namespace xyolo::testing {

// The box of a sphere's outline, from its analytic silhouette: the circle where the cone of rays
// from the camera touches it, projected (with the lens distortion) point by point.
inline cv::Rect2d analytic_sphere_box(const xyolo::dataset::CameraProfile& camera,
                                      const xyolo::dataset::CameraPose& pose,
                                      const cv::Vec3d& centre, double radius) {
  const cv::Vec3d c = pose.to_camera(centre);
  const double d = cv::norm(c);
  const cv::Vec3d axis = c / d, circle_centre = c * (1 - radius * radius / (d * d));
  const double circle_radius = radius * std::sqrt(d * d - radius * radius) / d;
  const cv::Vec3d e1 = cv::normalize(axis.cross(cv::Vec3d(0, 1, 0))), e2 = axis.cross(e1);
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (int k = 0; k < 3600; ++k) {
    const double t = 2 * CV_PI * k / 3600;
    const cv::Vec3d p = circle_centre + circle_radius * (std::cos(t) * e1 + std::sin(t) * e2);
    cv::Point2d pixel;
    EXPECT_TRUE(xyolo::dataset::project(camera, xyolo::dataset::CameraPose{}, p,
                                        pixel));  // already in camera coordinates
    x0 = std::min(x0, pixel.x), y0 = std::min(y0, pixel.y);
    x1 = std::max(x1, pixel.x), y1 = std::max(y1, pixel.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

inline bool well_inside(const cv::Rect2d& box, const xyolo::dataset::CameraProfile& camera) {
  return box.x > 2 && box.y > 2 && box.x + box.width < camera.width - 2 &&
         box.y + box.height < camera.height - 2;
}

}  // namespace xyolo::testing
