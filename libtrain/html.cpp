#include "html.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace xyolo::train {

std::string pct(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f%%", 100 * v);
  return text;
}

std::string html_head(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" +
         escape(title) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;max-width:1280px;margin:2em auto;padding:0 1em;color:#222}\n"
         "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
         "text-align:right}th{background:#f3f3f3}td:first-child{text-align:left}\n"
         ".deploy{font-size:1.3em;padding:.6em 1em;background:#eef6ee;border-left:6px solid #3a3}\n"
         "img{max-width:100%;display:block;margin:.5em 0}pre{background:#f6f6f6;padding:.6em;"
         "overflow-x:auto}\n</style></head><body>\n<h1>" +
         escape(title) + "</h1>\n";
}

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fixed(double v, int digits) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

// An <img> with the picture inline, as a PNG in base64 (OpenSSL's encoder).
std::string inline_png(const cv::Mat& image, const std::string& alt) {
  std::vector<uchar> png;
  if (image.empty() || !cv::imencode(".png", image, png)) return "";
  std::string base64(4 * ((png.size() + 2) / 3) + 1, '\0');
  const int length =
      EVP_EncodeBlock(reinterpret_cast<unsigned char*>(base64.data()), png.data(), int(png.size()));
  base64.resize(size_t(std::max(0, length)));
  return "<img alt=\"" + escape(alt) + "\" src=\"data:image/png;base64," + base64 + "\">";
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nlohmann::json();
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json();
  }
}

LossRows read_loss_csv(const fs::path& path) {
  LossRows rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header: iteration,images,loss,avg_loss,lr,images_per_s,elapsed_s,map50
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string v; std::getline(fields, v, ',');) f.push_back(v);
    if (f.size() < 7) continue;  // a torn last row after a kill
    try {
      rows.iterations.push_back(std::stoi(f[0]));
      rows.loss.push_back(std::stod(f[2]));
      rows.avg_loss.push_back(std::stod(f[3]));
      if (f.size() > 7 && !f[7].empty())
        rows.maps.emplace_back(rows.iterations.back(), std::stod(f[7]));
    } catch (const std::exception&) {
      rows.iterations.resize(rows.loss.size());
    }
  }
  return rows;
}

}  // namespace xyolo::train
