// Pictures for people: boxes drawn on images, grids of images, charts of dataset statistics.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/dataset/annotation.h"
#include "xyolo/dataset/labels.h"

namespace xyolo::dataset {

// A colour per class, the same in every picture xyolo draws.
cv::Scalar class_colour(int cls);

// Draws normalised boxes onto a BGR image with their class names (`names` may be empty).
void draw_boxes(cv::Mat& image, const std::vector<LabelBox>& boxes,
                const std::vector<std::string>& names);

// Draws an export's annotations as they were labelled: boxes, and goal posts as their polygons,
// in class colours (ball, goalpost, robot, others), with "C" for concealed and "B" for blurred.
void draw_annotations(cv::Mat& image, const std::vector<Annotation>& annotations);

// Tiles images (each scaled to cell size) into rows of `columns`, with an optional caption under
// each; grey where a row is short.
cv::Mat tile_images(const std::vector<cv::Mat>& images, int columns, cv::Size cell,
                    const std::vector<std::string>& captions = {});

// Writes a PNG/JPEG through a temporary name and a rename. Throws std::runtime_error.
void write_image_atomically(const std::string& path, const cv::Mat& image);

}  // namespace xyolo::dataset
