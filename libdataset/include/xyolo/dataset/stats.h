// Statistics of a Darknet dataset: what a person checks before spending training time on it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/dataset/annotation.h"

namespace xyolo::dataset {

struct ClassStats {
  std::string name;
  int boxes = 0;
  int images = 0;  // images with at least one box of the class
  // Box size sqrt(w*h) in pixels: < 4, 4-8, 8-16, 16-32, 32-64, 64-128, >= 128.
  std::array<int, 7> size_histogram{};
  cv::Mat heatmap;  // 64x64 CV_32S counts of box centres over the normalised image
};

struct DatasetStats {
  int images = 0;
  int negatives = 0;
  std::vector<ClassStats> classes;
  static const char* size_bucket_name(size_t bucket);
  std::string text() const;
};

// `dataset` as read_darknet reads it: every annotation a box whose type is a class name.
DatasetStats compute_stats(const Export& dataset, const std::vector<std::string>& class_names);

// A PNG-ready picture: per class a heatmap of box centres and a bar chart of box sizes.
cv::Mat stats_chart(const DatasetStats& stats);

}  // namespace xyolo::dataset
