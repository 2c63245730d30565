#include "xyolo/dataset/dataset.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "parallel.h"
#include "xyolo/dataset/progress.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {
namespace {

// Image names come from files others wrote: they must stay inside the image folder.
std::string unsafe_name_reason(const std::string& name) {
  if (name.empty()) return "empty image name";
  if (name.find('\\') != std::string::npos) return "a backslash in the image name";
  const fs::path path(name);
  if (path.is_absolute())
    return "an absolute image path: names must be relative to the image folder";
  for (const fs::path& part : path)
    if (part == "..") return "'..' in the image name would leave the image folder";
  return "";
}

void check_image_file(PreparedImage& image, const ImageEntry& entry, double max_megapixels,
                      Report& report) {
  const auto error = [&](const std::string& message) {
    report.error(entry.where, entry.name, -1, message);
  };
  if (!fs::is_regular_file(image.source)) return error("image missing on disk: " + image.source);
  std::vector<unsigned char> bytes;
  try {
    bytes = read_file_bytes(image.source);
  } catch (const InputError& e) {
    return error("image " + image.source + ": " + e.message());
  }
  const ImageHeader header = inspect_image_bytes(bytes);
  if (header.kind == ImageKind::kUnknown) return error("not a JPEG or PNG image: " + image.source);
  if (header.width <= 0 || header.height <= 0 || !header.complete)
    return error("truncated image: " + image.source);
  const double megapixels = double(header.width) * double(header.height) / 1e6;
  if (megapixels > max_megapixels) {
    char amount[64];
    std::snprintf(amount, sizeof amount, "%.0f MP, over the limit of %g MP", megapixels,
                  max_megapixels);
    return error("image " + image.source + " claims " + std::to_string(header.width) + "x" +
                 std::to_string(header.height) + " pixels in its header (" + amount +
                 "): not decoded; --max-megapixels raises the limit");
  }
  if (entry.width > 0 && (header.width != entry.width || header.height != entry.height))
    return error("image " + image.source + " is " + std::to_string(header.width) + "x" +
                 std::to_string(header.height) + " but the export says " +
                 std::to_string(entry.width) + "x" + std::to_string(entry.height));
  image.kind = header.kind;
  image.width = header.width;
  image.height = header.height;
  image.usable = true;
}

}  // namespace

PreparedDataset prepare_dataset(const std::vector<ExportInput>& inputs,
                                const DatasetOptions& options, Report& report) {
  PreparedDataset data;
  data.class_names = options.labels.classes.names;
  for (const ExportInput& input : inputs) {
    ReadOptions read = options.read;
    read.images_dir = input.images_dir;
    data.exports.push_back(read_export(input.path, read));
  }
  // Serial checks: names and duplicates.
  std::vector<std::pair<const Export*, const ImageEntry*>> entries;
  std::map<std::string, const ImageEntry*> seen;
  for (const Export& e : data.exports) {
    if (!options.use_images && e.format == ExportFormat::kImageTaggerLines)
      report.error({e.path, 0}, "", -1,
                   "the line format records no image sizes: give --images DIR");
    for (const ImageEntry& entry : e.images) {
      PreparedImage image;
      image.name = entry.name;
      image.where = entry.where;
      entries.emplace_back(&e, &entry);
      const std::string unsafe = unsafe_name_reason(entry.name);
      if (!unsafe.empty()) {
        report.error(entry.where, entry.name, -1, unsafe + " (rejected)");
      } else {
        image.source = (fs::path(entry.images_dir) / entry.name).lexically_normal().string();
        const std::string key = options.use_images ? image.source : entry.name;
        auto [it, fresh] = seen.emplace(key, &entry);
        if (!fresh)
          report.error(entry.where, entry.name, -1,
                       "duplicate image name (first at " + it->second->where.str() + ")");
        else
          image.usable = options.use_images || entry.width > 0;
        image.width = entry.width;
        image.height = entry.height;
      }
      image.group = group_of(entry.name, entry.imageset, options.split);
      data.images.push_back(std::move(image));
    }
  }
  // Parallel: image files, then labels (which need the sizes).
  Progress progress("check", data.images.size(), options.progress);
  parallel_for(data.images.size(), options.threads, [&](size_t i) {
    PreparedImage& image = data.images[i];
    const auto& [e, entry] = entries[i];
    if (image.usable && options.use_images) {
      image.usable = false;
      check_image_file(image, *entry, options.max_megapixels, report);
    }
    if (!image.usable) return progress.advance();
    if (entry->width > 0) {
      image.boxes = convert_annotations(*entry, e->boxes_are_labels, options.labels, report);
    } else {  // the line format: sizes come from the image files
      ImageEntry sized = *entry;
      sized.width = image.width;
      sized.height = image.height;
      image.boxes = convert_annotations(sized, e->boxes_are_labels, options.labels, report);
    }
    progress.advance();
  });
  progress.finish();
  return data;
}

void check_images_decode(PreparedDataset& data, const DatasetOptions& options, Report& report) {
  Progress progress("decode", data.images.size(), options.progress);
  parallel_for(data.images.size(), options.threads, [&](size_t i) {
    PreparedImage& image = data.images[i];
    if (image.usable && cv::imread(image.source, cv::IMREAD_COLOR).empty()) {
      report.error(image.where, image.name, -1, "image " + image.source + " cannot be decoded");
      image.usable = false;
    }
    progress.advance();
  });
  progress.finish();
}

nlohmann::json validation_report_json(const PreparedDataset& data, const Report& report,
                                      bool strict) {
  nlohmann::json json = report.to_json(strict);
  for (const Export& e : data.exports)
    json["exports"].push_back({{"path", e.path},
                               {"format", format_name(e.format)},
                               {"sha256", e.sha256},
                               {"images", e.images.size()}});
  return json;
}

}  // namespace xyolo::dataset
