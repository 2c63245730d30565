// The ImageTagger exports (line format, or YAML with -DXYOLO_FUZZ_YAML), read and then converted
// into Darknet boxes as `xyolo convert` does, so that the label rules see fuzzed geometry too.
#include "fuzz_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/labels.h"
#include "xyolo/dataset/readers.h"

using namespace xyolo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#ifdef XYOLO_FUZZ_YAML
  const std::string path = fuzz::write_scratch("export.yaml", data, size);
#else
  const std::string path = fuzz::write_scratch("export.txt", data, size);
#endif
  try {
#ifdef XYOLO_FUZZ_YAML
    dataset::Export exported = dataset::read_imagetagger_yaml(path);
#else
    dataset::Export exported = dataset::read_imagetagger_lines(path);
#endif
    dataset::Report report;
    for (dataset::ImageEntry& image : exported.images) {
      if (image.width <= 0 || image.height <= 0) image.width = 640, image.height = 480;
      dataset::convert_annotations(image, false, dataset::LabelOptions{}, report);
    }
  } catch (const dataset::InputError&) {
  }
  return 0;
}
