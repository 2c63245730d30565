// The in-memory form of an annotation export, whatever format it was read from.
#pragma once

#include <string>
#include <vector>

#include "xyolo/dataset/error.h"

namespace xyolo::dataset {

// A point in the export's pixel coordinates: continuous, (0,0) is the top-left corner of the image,
// (width, height) its bottom-right corner.
struct Point {
  double x = 0;
  double y = 0;
  bool operator==(const Point& o) const { return x == o.x && y == o.y; }
};

// One ImageTagger annotation: a type name and its vector (box corners, polygon or points).
struct Annotation {
  std::string type;
  bool in_image = true;  // false: "not in image", no vector
  bool blurred = false;
  bool concealed = false;
  std::vector<Point> vector;
  SourceLocation where;
};

// One image of an export with its annotations.
struct ImageEntry {
  std::string name;  // as the export names it, relative to the image folder
  int width = 0;     // 0 when the export does not record it (line format)
  int height = 0;
  std::string imageset;    // the imageset where the export knows it, else empty
  std::string images_dir;  // the folder `name` is relative to ("" when images are not used)
  std::vector<Annotation> annotations;
  SourceLocation where;
};

// Where an entry's image is: `name` under `images_dir` (`name` itself when there is no folder).
std::string image_path(const ImageEntry& entry);

enum class ExportFormat { kImageTaggerLines, kImageTaggerYaml, kDarknet };

// "lines", "yaml", "darknet".
const char* format_name(ExportFormat format);

// A whole export: every image it names, in the order it names them.
struct Export {
  std::string path;
  ExportFormat format = ExportFormat::kImageTaggerLines;
  std::string sha256;  // of the export file (of obj.data plus every label file for Darknet)
  // Darknet datasets hold finished boxes: by default they are taken as they are, not re-derived.
  bool boxes_are_labels = false;
  std::vector<ImageEntry> images;
};

}  // namespace xyolo::dataset
