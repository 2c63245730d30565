// Options shared by the commands that read exports (validate, convert, retrain), and the WxH
// parser of every command's size options.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "xyolo/dataset/dataset.h"

namespace xyolo::apps {

struct ExportOptions {
  std::vector<std::string> exports;
  std::vector<std::string> images;  // one for all, or one per export
  std::string format = "auto";
  std::string classes;    // Darknet ids: "0=ball,4=goalpost"
  std::string class_map;  // aliases: "goal=goalpost"
  std::string goalpost_boxes = "auto";
  std::string drop;  // "blurred,concealed"
  bool strict = false;
  bool no_images = false;
  std::string group_by = "auto";
  double test_fraction = 0.1;
  uint64_t seed = 1;
  int threads = 0;
  double min_side = 16.0;
  double side_scale = 2.0;
  double max_megapixels = 100;
  bool quiet = false;
};

// `exports_required` false: a command that can run without them (retrain --resume).
void add_export_options(CLI::App& command, ExportOptions& options, bool exports_required = true);

// "320x240" (or "320X240") as {320, 240}; throws std::invalid_argument naming `option` otherwise.
std::pair<int, int> parse_size(const std::string& text, const std::string& option = "--size");

// The library's options and inputs from the command line; throws std::invalid_argument.
dataset::DatasetOptions dataset_options(const ExportOptions& options);
std::vector<dataset::ExportInput> export_inputs(const ExportOptions& options);

}  // namespace xyolo::apps
