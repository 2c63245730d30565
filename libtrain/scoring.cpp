#include "xyolo/train/scoring.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/progress.h"
#include "xyolo/dataset/readers.h"

namespace xyolo::train {

TestScore score_test_list(const std::string& cfg, const std::string& weights,
                          const std::vector<std::string>& names, const std::string& dataset,
                          const ScoreOptions& options) {
  dataset::ReadOptions read;
  read.darknet_lists = {"valid"};
  const dataset::Export data = dataset::read_darknet(dataset, read);
  if (data.images.empty())
    throw std::runtime_error(dataset + ": the test list (valid= in obj.data) is empty");
  const infer::Thresholds scoring{.005f, options.nms, 0};  // every box: a PR curve needs them all
  TestScore score;
  score.images.resize(data.images.size());
  score.image_paths.resize(data.images.size());
  dataset::Progress progress("eval", data.images.size(), options.progress);
  std::atomic<size_t> next{0};
  const auto work = [&](infer::Detector& detector) {
    for (size_t i; (i = next++) < data.images.size();) {
      const dataset::ImageEntry& entry = data.images[i];
      const std::string path = dataset::image_path(entry);
      score.image_paths[i] = path;
      cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR), rgb;
      if (bgr.empty()) throw std::runtime_error(path + ": image cannot be read");
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      infer::ImageEvaluation& image = score.images[i];
      image.detections = detector.detect(rgb.data, rgb.cols, rgb.rows, scoring);
      for (const dataset::Annotation& a : entry.annotations) {
        const auto found = std::find(names.begin(), names.end(), a.type);
        const int cls = found == names.end() ? -1 : int(found - names.begin());
        image.truths.push_back({cls,
                                {float(a.vector[0].x), float(a.vector[0].y), float(a.vector[1].x),
                                 float(a.vector[1].y)}});
      }
      progress.advance();
    }
  };
  // One detector per thread: a detector keeps its buffers between frames.
  std::vector<std::unique_ptr<infer::Detector>> detectors;
  for (int t = 0; t < std::max(1, options.threads); ++t)
    detectors.push_back(std::make_unique<infer::Detector>(cfg, weights));
  std::vector<std::thread> pool;
  std::exception_ptr failure;
  std::mutex failure_lock;
  for (size_t t = 1; t < detectors.size(); ++t)
    pool.emplace_back([&, t] {
      try {
        work(*detectors[t]);
      } catch (...) {
        std::lock_guard<std::mutex> hold(failure_lock);
        failure = std::current_exception();
        next = data.images.size();
      }
    });
  try {
    work(*detectors[0]);
  } catch (...) {
    std::lock_guard<std::mutex> hold(failure_lock);
    failure = std::current_exception();
    next = data.images.size();
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  progress.finish();
  score.evaluation = infer::evaluate(score.images, names, options.evaluation);
  return score;
}

}  // namespace xyolo::train
