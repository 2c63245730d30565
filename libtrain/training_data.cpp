#include "xyolo/train/training_data.h"

#include <atomic>
#include <stdexcept>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/image_file.h"
#include "xyolo/dataset/split.h"

namespace xyolo::train {

namespace {

// A file's bytes as RGB pixels (imdecode gives imread's pixels).
void decode_rgb(const std::vector<uint8_t>& encoded, const std::string& name, cv::Mat& bgr,
                cv::Mat& rgb) {
  if (!encoded.empty()) cv::imdecode(encoded, cv::IMREAD_COLOR, &bgr);
  if (encoded.empty() || bgr.empty()) throw std::runtime_error(name + ": image cannot be read");
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
}

// Decoded at its own size, as `xyolo eval` reads it: the detector stretches it to the network
// input, so a run's validation and test scores are what `xyolo eval` prints for the same model.
// (Stretched here once with cv::resize instead, the 416x416 model of docs/benchmarks.md scored
// 19.3% where xyolo eval gave 22.9%: 40 test images make mAP sensitive to the last bit of a pixel.)
EvalImage eval_image(const dataset::ImageEntry& entry, const std::vector<std::string>& names) {
  const std::string path = dataset::image_path(entry);
  EvalImage image{entry.name, dataset::read_file_bytes(path), 0, 0, {}};
  cv::Mat bgr, rgb;  // decoded once here, so that a bad file stops the run before it trains
  decode_rgb(image.encoded, path, bgr, rgb);
  const int width = image.width = rgb.cols, height = image.height = rgb.rows;
  for (const dataset::LabelBox& b : dataset::boxes_of(entry, names))
    image.truths.push_back({b.cls,
                            {float((b.cx - b.w / 2) * width), float((b.cy - b.h / 2) * height),
                             float((b.cx + b.w / 2) * width), float((b.cy + b.h / 2) * height)}});
  return image;
}

std::vector<EvalImage> eval_images(const std::vector<const dataset::ImageEntry*>& entries,
                                   const std::vector<std::string>& names,
                                   const TrainingDataOptions& o) {
  std::vector<EvalImage> images(entries.size());
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    for (size_t i; (i = next++) < entries.size();) try {
        images[i] = eval_image(*entries[i], names);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < o.threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return images;
}

}  // namespace

TrainingData load_training_data(const std::string& path, const TrainingDataOptions& o) {
  dataset::ReadOptions read;
  read.darknet_lists = {"train"};
  const dataset::Export train = dataset::read_darknet(path, read);
  TrainingData data;
  data.class_names = dataset::class_names_of(train);
  if (train.images.empty())
    throw std::runtime_error(path + ": the train list (train= in obj.data) is empty");

  dataset::SplitOptions split_options;
  split_options.test_fraction = o.validation_fraction;
  split_options.seed = o.seed;
  split_options.group_by = o.group_by;
  std::vector<std::string> groups;
  for (const auto& entry : train.images)
    groups.push_back(dataset::group_of(entry.name, entry.imageset, split_options));
  dataset::Split split;
  if (o.validation_fraction > 0)
    split = dataset::split_by_groups(groups, split_options);
  else
    for (size_t i = 0; i < groups.size(); ++i) split.train.push_back(int(i));
  for (const auto& g : split.groups)
    if (g.test) data.validation_groups.push_back(g.name);

  for (int i : split.train) {
    const auto& entry = train.images[size_t(i)];
    dataset::LoaderItem item;
    item.path = dataset::image_path(entry);
    item.boxes = dataset::boxes_of(entry, data.class_names);
    for (const auto& b : item.boxes)
      if (b.cls < 0 || b.cls >= int(data.class_names.size()))
        throw std::runtime_error(item.path + ": a box of a class not in obj.names");
    data.train.push_back(std::move(item));
  }
  std::vector<const dataset::ImageEntry*> validation, test;
  for (int i : split.test) validation.push_back(&train.images[size_t(i)]);
  data.validation = eval_images(validation, data.class_names, o);

  read.darknet_lists = {"valid"};
  const dataset::Export test_list = dataset::read_darknet(path, read);
  for (const auto& entry : test_list.images) test.push_back(&entry);
  data.test = eval_images(test, data.class_names, o);
  return data;
}

std::vector<uint8_t> rgb_pixels(const EvalImage& image) {
  cv::Mat bgr, rgb;
  decode_rgb(image.encoded, image.name, bgr, rgb);
  return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

infer::Evaluation evaluate_images(infer::Detector& detector, const std::vector<EvalImage>& images,
                                  const std::vector<std::string>& names) {
  std::vector<infer::ImageEvaluation> results(images.size());
  const infer::Thresholds scoring{.005f, .45f, 0};  // eval's: every box, no cap
  cv::Mat bgr, rgb;  // reused: every image of a dataset has the same size, as a rule
  for (size_t i = 0; i < images.size(); ++i) {
    decode_rgb(images[i].encoded, images[i].name, bgr, rgb);
    results[i].detections = detector.detect(rgb.data, rgb.cols, rgb.rows, scoring);
    results[i].truths = images[i].truths;
  }
  return infer::evaluate(results, names);
}

}  // namespace xyolo::train
