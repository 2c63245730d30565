#include "xyolo/dataset/stats.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/draw.h"

namespace xyolo::dataset {

const char* DatasetStats::size_bucket_name(size_t bucket) {
  static const char* kNames[] = {"<4", "4-8", "8-16", "16-32", "32-64", "64-128", ">=128"};
  return kNames[bucket];
}

DatasetStats compute_stats(const Export& dataset, const std::vector<std::string>& class_names) {
  DatasetStats stats;
  for (const std::string& name : class_names) {
    ClassStats c;
    c.name = name;
    c.heatmap = cv::Mat::zeros(64, 64, CV_32S);
    stats.classes.push_back(c);
  }
  for (const ImageEntry& image : dataset.images) {
    ++stats.images;
    std::set<size_t> present;
    for (const Annotation& a : image.annotations) {
      auto it = std::find(class_names.begin(), class_names.end(), a.type);
      if (it == class_names.end() || a.vector.size() != 2) continue;
      ClassStats& c = stats.classes[size_t(it - class_names.begin())];
      present.insert(size_t(it - class_names.begin()));
      ++c.boxes;
      const double w = a.vector[1].x - a.vector[0].x, h = a.vector[1].y - a.vector[0].y;
      const double side = std::sqrt(std::max(0.0, w * h));
      size_t bucket = side < 4 ? 0 : std::min<size_t>(6, size_t(std::floor(std::log2(side))) - 1);
      ++c.size_histogram[bucket];
      const double cx = (a.vector[0].x + a.vector[1].x) / 2 / image.width;
      const double cy = (a.vector[0].y + a.vector[1].y) / 2 / image.height;
      ++c.heatmap.at<int>(std::clamp(int(cy * 64), 0, 63), std::clamp(int(cx * 64), 0, 63));
    }
    for (size_t k : present) ++stats.classes[k].images;
    if (present.empty()) ++stats.negatives;
  }
  return stats;
}

std::string DatasetStats::text() const {
  std::ostringstream out;
  out << images << " images, " << negatives << " without boxes";
  if (images) out << " (" << 100 * negatives / images << "%)";
  out << "\n";
  char line[160];
  std::snprintf(line, sizeof line, "%-12s %6s %7s   box size sqrt(w*h) in px:", "class", "boxes",
                "images");
  out << line << "\n" << std::string(28, ' ');
  for (size_t b = 0; b < 7; ++b)
    std::snprintf(line, sizeof line, "%7s", size_bucket_name(b)), out << line;
  out << "\n";
  for (const ClassStats& c : classes) {
    std::snprintf(line, sizeof line, "%-12s %6d %7d  ", c.name.c_str(), c.boxes, c.images);
    out << line;
    for (size_t b = 0; b < 7; ++b)
      std::snprintf(line, sizeof line, "%7d", c.size_histogram[b]), out << line;
    out << "\n";
  }
  return out.str();
}

cv::Mat stats_chart(const DatasetStats& stats) {
  const int panel = 256, bars_width = 320, caption = 24;
  cv::Mat chart(int(stats.classes.size()) * (panel + caption), panel + bars_width, CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (size_t k = 0; k < stats.classes.size(); ++k) {
    const ClassStats& c = stats.classes[k];
    const int top = int(k) * (panel + caption);
    cv::putText(chart,
                c.name + ": " + std::to_string(c.boxes) + " boxes in " + std::to_string(c.images) +
                    " images; box centres | sizes sqrt(w*h), px",
                {4, top + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    double max_count = 0;
    cv::minMaxLoc(c.heatmap, nullptr, &max_count);
    cv::Mat scaled, coloured;
    c.heatmap.convertTo(scaled, CV_8U, max_count > 0 ? 255.0 / max_count : 0);
    cv::applyColorMap(scaled, coloured, cv::COLORMAP_INFERNO);
    cv::resize(coloured, chart(cv::Rect(0, top + caption, panel, panel)), {panel, panel}, 0, 0,
               cv::INTER_NEAREST);
    const int most =
        std::max(1, *std::max_element(c.size_histogram.begin(), c.size_histogram.end()));
    const int bar = (bars_width - 40) / 7;
    for (size_t b = 0; b < 7; ++b) {
      const int height = (panel - 40) * c.size_histogram[b] / most;
      const int x = panel + 20 + int(b) * bar, base = top + caption + panel - 24;
      cv::rectangle(chart, {x, base - height}, {x + bar - 6, base}, class_colour(int(k)), -1);
      cv::putText(chart, DatasetStats::size_bucket_name(b), {x, base + 14},
                  cv::FONT_HERSHEY_SIMPLEX, 0.33, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::putText(chart, std::to_string(c.size_histogram[b]), {x, base - height - 4},
                  cv::FONT_HERSHEY_SIMPLEX, 0.33, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  return chart;
}

}  // namespace xyolo::dataset
