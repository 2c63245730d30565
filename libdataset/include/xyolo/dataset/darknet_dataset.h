// A Darknet dataset read back with its class names, and its boxes as normalised labels.
#pragma once

#include <string>
#include <vector>

#include "xyolo/dataset/anchors.h"
#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"

namespace xyolo::dataset {

struct LoadedDataset {
  Export data;
  std::vector<std::string> class_names;
};

// obj.names beside the dataset's obj.data, then any annotation type it does not name.
std::vector<std::string> class_names_of(const Export& data);

// Reads a Darknet dataset (folder or obj.data) with its class names.
LoadedDataset load_darknet_dataset(const std::string& path);

// An image's annotations (2-point boxes with class-name types) back as normalised boxes.
std::vector<LabelBox> boxes_of(const ImageEntry& image, const std::vector<std::string>& names);

// Every box of the data, sized as a network of width x height sees it (training stretches each
// image to the network): what k-means anchors are computed from.
std::vector<BoxSize> box_sizes_at(const Export& data, int width, int height);

}  // namespace xyolo::dataset
