// Readers for the annotation exports RoboCup teams have. Each returns an Export; a malformed file
// throws InputError naming the file and line.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "xyolo/dataset/annotation.h"

namespace xyolo::dataset {

struct ReadOptions {
  std::optional<ExportFormat> format;  // unset: detected from the file
  std::string images_dir;              // folder the export's image names are relative to
  // Darknet datasets: class id -> annotation type ("0=ball,4=goalpost"); ids not named here take
  // their obj.names name.
  std::map<int, std::string> darknet_types;
  // Darknet datasets: the obj.data lists to read ("test" is read where "valid" is absent).
  std::vector<std::string> darknet_lists = {"train", "valid"};
};

// Line format by content (`A|B|C` lines), YAML by its top-level keys, Darknet by obj.data (a
// folder holding one, or a file with `classes=`/`train=` lines). Throws InputError when unsure.
ExportFormat detect_format(const std::string& path);

// ExportFormat from "lines", "yaml" or "darknet"; throws std::invalid_argument otherwise.
ExportFormat parse_format_name(const std::string& name);

Export read_export(const std::string& path, const ReadOptions& options = {});

// ImageTagger's line (upload) format: `IMAGE|TYPE|{"x1": 1, "y1": 2, ...}|FLAGS`, flags b/c,
// `IMAGE|TYPE|not in image` or `{}`; single quotes and a trailing comma before } as ImageTagger
// tolerates them. Records no image sizes (width = height = 0).
Export read_imagetagger_lines(const std::string& path);

// ImageTagger YAML: per-imageset (`metadata:` + `labels:`), TORSO-21 merged (`images:`) and the
// older goalpostToYaml (`set:` + `images:`, `inimage`, `vector: [notinimage]`).
Export read_imagetagger_yaml(const std::string& path);

// A Darknet dataset: obj.data (or the folder holding it), obj.names, the train/valid lists, and a
// label file per image (next to it, else by the original Darknet's images->labels rule). Boxes
// become 2-point vectors in pixels of the image, whose size is read from its header.
Export read_darknet(const std::string& path, const ReadOptions& options = {});

// The label path the original Darknet (pjreddie, Debian's) derives from an image path: the first
// "images", "JPEGImages", "raw", ".jpg", ".png", ".JPG", ".JPEG" each replaced once, in that order.
std::string pjreddie_label_path(const std::string& image_path);

// The label path AlexeyAB's Darknet uses: the image's extension replaced by ".txt".
std::string alexeyab_label_path(const std::string& image_path);

// Whether `path` lies inside `folder` (or is it), by names alone: both made absolute and lexically
// normal, symlinks not resolved (those inside a folder are the user's). How names that others
// wrote, in lists and manifests, are kept inside the folders the user gave.
bool path_inside(const std::string& folder, const std::string& path);

// Lower-case hex SHA-256 of a file's bytes.
std::string sha256_file(const std::string& path);

}  // namespace xyolo::dataset
