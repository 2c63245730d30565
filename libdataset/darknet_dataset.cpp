#include "xyolo/dataset/darknet_dataset.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace xyolo::dataset {

std::vector<std::string> class_names_of(const Export& data) {
  // Class order comes from obj.names, beside obj.data in datasets xyolo writes; types it does not
  // name follow in the order met.
  std::vector<std::string> names;
  const std::filesystem::path base = std::filesystem::path(data.path).parent_path();
  std::ifstream in(base / "obj.names");
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) names.push_back(line);
  for (const auto& image : data.images)
    for (const auto& a : image.annotations)
      if (std::find(names.begin(), names.end(), a.type) == names.end()) names.push_back(a.type);
  return names;
}

LoadedDataset load_darknet_dataset(const std::string& path) {
  LoadedDataset loaded;
  loaded.data = read_darknet(path);
  loaded.class_names = class_names_of(loaded.data);
  return loaded;
}

std::vector<LabelBox> boxes_of(const ImageEntry& image, const std::vector<std::string>& names) {
  std::vector<LabelBox> boxes;
  for (const auto& a : image.annotations) {
    const int cls = int(std::find(names.begin(), names.end(), a.type) - names.begin());
    const double W = image.width, H = image.height;
    boxes.push_back({cls, (a.vector[0].x + a.vector[1].x) / 2 / W,
                     (a.vector[0].y + a.vector[1].y) / 2 / H, (a.vector[1].x - a.vector[0].x) / W,
                     (a.vector[1].y - a.vector[0].y) / H});
  }
  return boxes;
}

std::vector<BoxSize> box_sizes_at(const Export& data, int width, int height) {
  const std::vector<std::string> names = class_names_of(data);
  std::vector<BoxSize> sizes;
  for (const auto& image : data.images)
    for (const auto& b : boxes_of(image, names))
      if (b.w > 0 && b.h > 0) sizes.push_back({b.w * width, b.h * height});
  return sizes;
}

}  // namespace xyolo::dataset
