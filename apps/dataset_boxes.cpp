#include "dataset_boxes.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace xyolo::apps {

LoadedDataset load_darknet_dataset(const std::string& path) {
  LoadedDataset loaded;
  loaded.data = dataset::read_darknet(path);
  std::vector<std::string> names;
  for (const auto& image : loaded.data.images)
    for (const auto& a : image.annotations)
      if (std::find(names.begin(), names.end(), a.type) == names.end()) names.push_back(a.type);
  // Class order comes from obj.names, beside obj.data in datasets xyolo writes.
  const std::filesystem::path base = std::filesystem::path(loaded.data.path).parent_path();
  std::ifstream in(base / "obj.names");
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) loaded.class_names.push_back(line);
  for (const std::string& n : names)
    if (std::find(loaded.class_names.begin(), loaded.class_names.end(), n) ==
        loaded.class_names.end())
      loaded.class_names.push_back(n);
  return loaded;
}

std::vector<dataset::LabelBox> boxes_of(const dataset::ImageEntry& image,
                                        const std::vector<std::string>& names) {
  std::vector<dataset::LabelBox> boxes;
  for (const auto& a : image.annotations) {
    const int cls = int(std::find(names.begin(), names.end(), a.type) - names.begin());
    const double W = image.width, H = image.height;
    boxes.push_back({cls, (a.vector[0].x + a.vector[1].x) / 2 / W,
                     (a.vector[0].y + a.vector[1].y) / 2 / H, (a.vector[1].x - a.vector[0].x) / W,
                     (a.vector[1].y - a.vector[0].y) / H});
  }
  return boxes;
}

}  // namespace xyolo::apps
