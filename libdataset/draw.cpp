#include "xyolo/dataset/draw.h"

#include <unistd.h>
#include <cerrno>
#include <cstring>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace xyolo::dataset {

cv::Scalar class_colour(int cls) {
  static const cv::Scalar kColours[] = {
      {0, 140, 255}, {255, 80, 200}, {255, 200, 0}, {60, 220, 60}, {80, 80, 255}};
  return kColours[size_t(cls) % 5];
}

void draw_annotations(cv::Mat& image, const std::vector<Annotation>& annotations) {
  const int thickness = std::max(1, int(std::round(std::min(image.cols, image.rows) / 300.0)));
  for (const Annotation& a : annotations) {
    if (!a.in_image || a.vector.empty()) continue;
    const int cls = a.type == "ball" ? 0 : a.type == "goalpost" ? 1 : a.type == "robot" ? 2 : 3;
    std::vector<cv::Point> points;
    for (const Point& p : a.vector)
      points.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
    if (a.vector.size() == 2) {
      cv::rectangle(image, points[0], points[1], class_colour(cls), thickness);
    } else {
      std::vector<cv::Point> hull;
      cv::convexHull(points, hull);  // ImageTagger stores the corners in any order
      cv::polylines(image, hull, true, class_colour(cls), thickness, cv::LINE_AA);
    }
    const std::string flags = std::string(a.concealed ? "C" : "") + (a.blurred ? "B" : "");
    if (!flags.empty())
      cv::putText(image, flags, points[0] + cv::Point(2, -3), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  class_colour(cls), 1, cv::LINE_AA);
  }
}

void draw_boxes(cv::Mat& image, const std::vector<LabelBox>& boxes,
                const std::vector<std::string>& names) {
  const double W = image.cols, H = image.rows;
  const int thickness = std::max(1, int(std::round(std::min(W, H) / 300)));
  for (const LabelBox& b : boxes) {
    const cv::Point p1(int(std::round((b.cx - b.w / 2) * W)),
                       int(std::round((b.cy - b.h / 2) * H)));
    const cv::Point p2(int(std::round((b.cx + b.w / 2) * W)),
                       int(std::round((b.cy + b.h / 2) * H)));
    cv::rectangle(image, p1, p2, class_colour(b.cls), thickness, cv::LINE_AA);
    if (size_t(b.cls) < names.size())
      cv::putText(image, names[b.cls], {p1.x, std::max(10, p1.y - 3)}, cv::FONT_HERSHEY_SIMPLEX,
                  0.35 * thickness, class_colour(b.cls), thickness, cv::LINE_AA);
  }
}

cv::Mat tile_images(const std::vector<cv::Mat>& images, int columns, cv::Size cell,
                    const std::vector<std::string>& captions) {
  const int caption_height = captions.empty() ? 0 : 18;
  const int rows = (int(images.size()) + columns - 1) / columns;
  cv::Mat grid(rows * (cell.height + caption_height), columns * cell.width, CV_8UC3,
               cv::Scalar(60, 60, 60));
  for (size_t i = 0; i < images.size(); ++i) {
    const int x = int(i % size_t(columns)) * cell.width,
              y = int(i / size_t(columns)) * (cell.height + caption_height);
    cv::Mat target = grid(cv::Rect(x, y, cell.width, cell.height));
    cv::resize(images[i], target, cell, 0, 0, cv::INTER_AREA);
    if (i < captions.size())
      cv::putText(grid, captions[i], {x + 4, y + cell.height + 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(240, 240, 240), 1, cv::LINE_AA);
  }
  return grid;
}

void write_image_atomically(const std::string& path, const cv::Mat& image) {
  const std::filesystem::path target(path);
  const std::string temporary =
      (target.parent_path() / ("." + target.filename().string() + ".tmp-" +
                               std::to_string(getpid()) + target.extension().string()))
          .string();
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 9};  // ignored for other formats
  if (!cv::imwrite(temporary, image, params))
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  std::filesystem::rename(temporary, target);
}

}  // namespace xyolo::dataset
