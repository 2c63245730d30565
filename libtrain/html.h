// What the self-contained HTML reports share (private to libtrain): escaping, number formats,
// pictures inline as base64 PNGs, the page's head and style, and a run's files read leniently.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace xyolo::train {

std::string escape(const std::string& text);
std::string fixed(double v, int digits);
std::string pct(double fraction);  // "12.3%"

// An <img> with the picture inline, as a PNG in base64 (OpenSSL's encoder); "" for no picture.
std::string inline_png(const cv::Mat& image, const std::string& alt);

// <!DOCTYPE html> ... <body><h1>title</h1>, with the reports' one style sheet.
std::string html_head(const std::string& title);

// The JSON in `path`, or null when it is missing or unreadable.
nlohmann::json read_json(const std::filesystem::path& path);

// loss.csv of a training run; a torn last row (after a kill) is skipped.
struct LossRows {
  std::vector<int> iterations;
  std::vector<double> loss, avg_loss;
  std::vector<std::pair<int, double>> maps;
};
LossRows read_loss_csv(const std::filesystem::path& path);

}  // namespace xyolo::train
