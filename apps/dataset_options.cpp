#include "dataset_options.h"

#include <iostream>
#include <regex>
#include <stdexcept>

namespace xyolo::apps {

std::pair<int, int> parse_size(const std::string& text, const std::string& option) {
  std::smatch m;
  static const std::regex form(R"(^(\d{1,5})[xX](\d{1,5})$)");
  if (!std::regex_match(text, m, form) || std::stoi(m[1].str()) < 1 || std::stoi(m[2].str()) < 1)
    throw std::invalid_argument(option + " " + text + ": expected WIDTHxHEIGHT, e.g. 256x256");
  return {std::stoi(m[1].str()), std::stoi(m[2].str())};
}

void add_export_options(CLI::App& c, ExportOptions& o, bool exports_required) {
  CLI::Option* exports = c.add_option(
      "exports", o.exports, "ImageTagger exports (line format or YAML) or Darknet datasets");
  if (exports_required) exports->required();
  c.add_option("--images", o.images,
               "folder of the images: one for all exports, or one per export");
  c.add_option("--format", o.format, "auto, lines, yaml or darknet")->capture_default_str();
  c.add_option("--classes", o.classes, "Darknet input: class id -> type, e.g. 0=ball,4=goalpost");
  c.add_option("--class-map", o.class_map, "extra type aliases, e.g. 'goal=goalpost,Ball=ball'");
  c.add_option("--goalpost-boxes", o.goalpost_boxes,
               "auto (foot rule for ImageTagger, as-is for Darknet), foot or as-is")
      ->capture_default_str();
  c.add_option("--drop", o.drop,
               "drop annotations flagged blurred and/or concealed: 'blurred,concealed'");
  c.add_flag("--strict", o.strict,
             "fail on any warning (unknown types, clipped points, duplicates)");
  c.add_flag("--no-images", o.no_images, "labels only: sizes from the export, no image checks");
  c.add_option("--group-by", o.group_by, "split groups: auto, imageset, none or regex:PATTERN")
      ->capture_default_str();
  c.add_option("--test-fraction", o.test_fraction, "share of images in the test split")
      ->capture_default_str();
  c.add_option("--seed", o.seed, "split seed")->capture_default_str();
  c.add_option("--threads", o.threads, "worker threads (0: all cores)")->capture_default_str();
  c.add_option("--foot-min-side", o.min_side, "goal-post foot box: minimum side in pixels")
      ->capture_default_str();
  c.add_option("--foot-side-scale", o.side_scale, "goal-post foot box: side = scale x foot width")
      ->capture_default_str();
  c.add_option("--max-megapixels", o.max_megapixels,
               "refuse images whose header claims more pixels than this (before decoding them)")
      ->capture_default_str();
  c.add_flag("--quiet", o.quiet, "no progress lines");
}

dataset::DatasetOptions dataset_options(const ExportOptions& o) {
  dataset::DatasetOptions d;
  if (o.format != "auto") d.read.format = dataset::parse_format_name(o.format);
  for (const std::string& item : CLI::detail::split(o.classes, ',')) {
    if (item.empty()) continue;
    const size_t equals = item.find('=');
    if (equals == std::string::npos)
      throw std::invalid_argument("--classes: '" + item + "' is not ID=TYPE");
    d.read.darknet_types[std::stoi(item.substr(0, equals))] = item.substr(equals + 1);
  }
  d.labels.classes.add_aliases(o.class_map);
  if (o.goalpost_boxes == "foot")
    d.labels.goalpost_boxes = dataset::GoalpostBoxes::kFoot;
  else if (o.goalpost_boxes == "as-is")
    d.labels.goalpost_boxes = dataset::GoalpostBoxes::kAsIs;
  else if (o.goalpost_boxes != "auto")
    throw std::invalid_argument("--goalpost-boxes: expected auto, foot or as-is");
  for (const std::string& item : CLI::detail::split(o.drop, ',')) {
    if (item == "blurred")
      d.labels.drop_blurred = true;
    else if (item == "concealed")
      d.labels.drop_concealed = true;
    else if (!item.empty())
      throw std::invalid_argument("--drop: '" + item + "' (expected blurred, concealed)");
  }
  d.labels.foot.min_side_px = o.min_side;
  d.labels.foot.side_scale = o.side_scale;
  d.split.group_by = o.group_by;
  d.split.test_fraction = o.test_fraction;
  d.split.seed = o.seed;
  d.strict = o.strict;
  d.use_images = !o.no_images;
  d.threads = o.threads;
  d.max_megapixels = o.max_megapixels;
  d.progress = o.quiet ? nullptr : &std::cerr;
  return d;
}

std::vector<dataset::ExportInput> export_inputs(const ExportOptions& o) {
  if (!o.no_images && o.images.empty()) {
    bool all_darknet = true;
    for (const std::string& e : o.exports)
      all_darknet = all_darknet && dataset::detect_format(e) == dataset::ExportFormat::kDarknet;
    if (!all_darknet)
      throw std::invalid_argument("give --images DIR (or --no-images for labels only)");
  }
  if (o.images.size() > 1 && o.images.size() != o.exports.size())
    throw std::invalid_argument("give one --images for all exports or one per export (" +
                                std::to_string(o.exports.size()) + ")");
  std::vector<dataset::ExportInput> inputs;
  for (size_t i = 0; i < o.exports.size(); ++i)
    inputs.push_back(
        {o.exports[i], o.images.empty() ? "" : o.images[o.images.size() == 1 ? 0 : i]});
  return inputs;
}

}  // namespace xyolo::apps
