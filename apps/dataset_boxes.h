// A Darknet dataset's boxes as the apps draw and count them.
#pragma once

#include <string>
#include <vector>

#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"

namespace xyolo::apps {

struct LoadedDataset {
  dataset::Export data;
  std::vector<std::string> class_names;
};

// Reads a Darknet dataset (folder or obj.data) with its class names.
LoadedDataset load_darknet_dataset(const std::string& path);

// An image's annotations (2-point boxes with class-name types) back as normalised boxes.
std::vector<dataset::LabelBox> boxes_of(const dataset::ImageEntry& image,
                                        const std::vector<std::string>& names);

}  // namespace xyolo::apps
