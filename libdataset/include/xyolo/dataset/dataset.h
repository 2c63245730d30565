// The conversion pipeline: exports in, a checked and split Darknet dataset out.
//
//   Report report;
//   PreparedDataset data = prepare_dataset({{"export.yaml", "images/"}}, options, report);
//   if (report.ok(options.strict)) write_darknet_dataset(data, "out/", write_options, report);
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "xyolo/dataset/annotation.h"
#include "xyolo/dataset/image_file.h"
#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/report.h"
#include "xyolo/dataset/split.h"

namespace xyolo::dataset {

// One export to read and the folder its image names are relative to.
struct ExportInput {
  std::string path;
  std::string images_dir;
};

struct DatasetOptions {
  ReadOptions read;  // format and Darknet class ids; images_dir comes from each ExportInput
  LabelOptions labels;
  SplitOptions split;
  bool strict = false;               // warnings fail too
  bool use_images = true;            // false (--no-images): labels only, sizes from the export
  bool decode_images = false;        // decode every image to prove it readable (validate)
  int threads = 0;                   // 0: all cores
  double max_megapixels = 100;       // images whose header claims more are errors, never decoded
  std::ostream* progress = nullptr;  // progress lines (nullptr: silent)
};

// An image ready to be written: where it is, its size and its boxes.
struct PreparedImage {
  std::string name;    // as the export names it
  std::string source;  // path on disk ("" without images)
  ImageKind kind = ImageKind::kUnknown;
  int width = 0;
  int height = 0;
  std::string group;     // split group
  SourceLocation where;  // where the export names the image
  // Given sides (e.g. augmented copies of a split dataset) replace the grouped split when any is
  // set.
  enum class Side { kSplit, kTrain, kTest } side = Side::kSplit;
  std::vector<LabelBox> boxes;
  bool usable = false;  // false when a problem was reported for the image itself
};

struct PreparedDataset {
  std::vector<Export> exports;
  std::vector<PreparedImage> images;
  std::vector<std::string> class_names;
};

// Reads every export, checks image names (no "../" or absolute paths: a security boundary; no
// duplicates), image files (present, JPEG or PNG, not truncated, the size the export says) and
// annotations, and converts them. Every problem goes into `report`; malformed export files throw
// InputError. Nothing is written.
PreparedDataset prepare_dataset(const std::vector<ExportInput>& inputs,
                                const DatasetOptions& options, Report& report);

// Decodes every usable image, reporting those that cannot be decoded. Used by validate; the
// writer decodes as it writes.
void check_images_decode(PreparedDataset& data, const DatasetOptions& options, Report& report);

enum class ImageMode { kHardlink, kSymlink, kCopy };

struct WriteOptions {
  std::optional<std::pair<int, int>> resize;  // stretch every image to width x height
  bool absolute_paths =
      false;  // lists hold absolute paths instead of paths relative to the dataset
  ImageMode image_mode = ImageMode::kHardlink;  // hardlink falls back to a copy across file systems
  bool overwrite = false;
  int jpeg_quality = 95;
};

// What was written, for the terminal and for dataset.json.
struct WriteSummary {
  Split split;
  nlohmann::json dataset_json;
  // Per side: images, negatives, boxes per class; groups with their side.
  std::string text() const;
};

// Splits and writes the dataset: obj.names, obj.data, train.txt, test.txt, images/ (each label
// file next to its image, AlexeyAB's rule, and under labels/, the original Darknet's), backup/,
// dataset.json and validation.json. Everything is built in a sibling temporary folder and renamed
// into place: a failure leaves nothing behind. Throws InputError or std::runtime_error; problems
// found while writing (undecodable images) also go into `report`.
WriteSummary write_darknet_dataset(const PreparedDataset& data, const std::string& out_dir,
                                   const DatasetOptions& options, const WriteOptions& write,
                                   Report& report);

// The validation report of schemas/validation-report.schema.json for these exports.
nlohmann::json validation_report_json(const PreparedDataset& data, const Report& report,
                                      bool strict);

// Writes `text` to `path` through a temporary file and a rename.
void write_file_atomically(const std::string& path, const std::string& text);

// Where this process builds `out` before renaming it into place: ".NAME.TAG-PID" beside it. TAG
// is "partial" (a folder being built), "old" (the folder it replaces) or "augment" (scratch).
std::string temporary_sibling(const std::string& out, const std::string& tag);

// Removes what killed processes left beside `out`: temporary_sibling() folders and files whose
// process is gone. Commands call it before they build `out`, so that kills do not pile up hidden
// copies of a dataset.
void remove_leftovers_of_killed_runs(const std::string& out);

}  // namespace xyolo::dataset
