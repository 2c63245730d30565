// A Darknet dataset as training sees it: the train list for the loader, a validation part carved
// from it by whole groups (like the dataset's own split), and the test list, both kept in memory,
// as their files' bytes, for the evaluator.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xyolo/dataset/loader.h"
#include "xyolo/infer/detector.h"
#include "xyolo/infer/evaluate.h"

namespace xyolo::train {

// An evaluation image: its file's bytes, decoded for each evaluation at its own size (the detector
// stretches it to the network input, as `xyolo eval` does), and its truths in its pixels. Held as
// pixels, the validation and test images of 10,000 640x480 sources took 2.3 GB.
struct EvalImage {
  std::string name;
  std::vector<uint8_t> encoded;
  int width = 0, height = 0;
  std::vector<infer::Truth> truths;
};

// The image's pixels, 8-bit RGB interleaved, width x height, as `xyolo eval` reads its file.
std::vector<uint8_t> rgb_pixels(const EvalImage& image);

struct TrainingData {
  std::vector<dataset::LoaderItem> train;
  std::vector<EvalImage> validation, test;
  std::vector<std::string> class_names;
  std::vector<std::string> validation_groups;
};

struct TrainingDataOptions {
  double validation_fraction = 0.1;  // of the train list, by whole groups; 0: none
  uint64_t seed = 1;
  std::string group_by = "auto";  // as dataset::SplitOptions
  int threads = 2;                // decoding the evaluation images
};

// Reads obj.data's train and valid lists (dataset::read_darknet). Throws when the train list is
// empty or a class id is beyond obj.names.
TrainingData load_training_data(const std::string& dataset_path,
                                const TrainingDataOptions& options);

// mAP@0.5 and the rest with AlexeyAB's rules (detections above 0.005 after NMS 0.45) of
// `detector` on `images`.
infer::Evaluation evaluate_images(infer::Detector& detector, const std::vector<EvalImage>& images,
                                  const std::vector<std::string>& class_names);

}  // namespace xyolo::train
