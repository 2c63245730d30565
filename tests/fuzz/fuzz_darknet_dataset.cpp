// A Darknet dataset: obj.data, obj.names, train.txt and one label file, cut from one input at
// "\n====\n" (fuzz_support.h); images/a.png and images/b.jpg are real 8x8 images.
#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool images_written = [] {
    std::filesystem::create_directories(fuzz::scratch_dir() + "/set/images");
    const cv::Mat pixels(8, 8, CV_8UC3, cv::Scalar(40, 120, 200));
    return cv::imwrite(fuzz::scratch_dir() + "/set/images/a.png", pixels) &&
           cv::imwrite(fuzz::scratch_dir() + "/set/images/b.jpg", pixels);
  }();
  if (!images_written) return 0;
  const std::vector<std::string> parts = fuzz::split_parts(data, size, 4);
  const std::string data_file = fuzz::write_scratch("set/obj.data", parts[0]);
  fuzz::write_scratch("set/obj.names", parts[1]);
  fuzz::write_scratch("set/train.txt", parts[2]);
  fuzz::write_scratch("set/images/a.txt", parts[3]);
  try {
    dataset::ReadOptions options;
    dataset::Export exported = dataset::read_darknet(data_file, options);
    dataset::Report report;
    for (const dataset::ImageEntry& image : exported.images)
      dataset::convert_annotations(image, exported.boxes_are_labels, dataset::LabelOptions{},
                                   report);
  } catch (const dataset::InputError&) {
  }
  return 0;
}
