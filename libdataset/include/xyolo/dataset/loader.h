// The trainer's data feed: augmented network-sized batches made on worker threads ahead of the
// training step. Each image is decoded once and kept in memory while the cache has room.
//
//   BatchLoader loader(items, options);
//   for (;;) { const Batch& batch = loader.next(); train_step(batch.images.data(), batch.boxes); }
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/dataset/augment.h"

namespace xyolo::dataset {

// One training image: a file (decoded on first use) or pixels already in memory.
struct LoaderItem {
  std::string path;
  cv::Mat image;  // BGR 8-bit; used when path is empty
  std::vector<LabelBox> boxes;
};

struct LoaderOptions {
  int batch = 64;
  int workers = 2;   // 0: the consumer makes every batch in next()
  int prefetch = 2;  // batches made ahead of the consumer
  size_t cache_bytes =
      size_t(2) << 30;  // decoded images kept up to this; beyond, decoded each time
  uint64_t seed = 1;
  uint64_t first_batch = 0;  // the first batch next() gives (a resumed run goes on where it was)
  // Niceness of the workers (Linux): > 0 lets the training step's threads go first on shared
  // cores, so the workers fill the time the step leaves idle.
  int worker_nice = 0;
  // Threads next() splits a batch's images over when it makes the batch itself: the step waits
  // for it meanwhile, so its cores are free (the first epoch, where every image is decoded).
  int caller_threads = 1;
  AugmentConfig augment;
  // The size of batch k's images (AlexeyAB's multi-scale training), called on the worker threads;
  // empty: every batch is augment.output's size.
  std::function<cv::Size(uint64_t batch)> output_size;
};

struct Batch {
  uint64_t index = 0;
  int width = 0, height = 0;  // of its images
  // batch x 3 x height x width floats in [0, 1], RGB planes: Darknet's input layout.
  std::vector<float> images;
  std::vector<std::vector<LabelBox>> boxes;  // per image, normalised to the network input
  AugmentCounts counts;
};

class BatchLoader {
 public:
  BatchLoader(std::vector<LoaderItem> items, LoaderOptions options);
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // Batch first_batch, first_batch + 1, ... in order. When it is not ready, next() makes its
  // images that no worker has taken, on caller_threads, beside the workers (made_by_caller()).
  // Image j of batch k is item order[(k * batch + j) mod N] of a seeded shuffle per epoch,
  // augmented with its own generator, so the sequence depends on the seed only, not on the
  // workers or who made it. Rethrows a worker's error.
  const Batch& next();

  // Batches whose images next() helped make because they were not ready (starved workers, or
  // none).
  size_t made_by_caller() const;
  size_t cached_images() const;
  size_t cached_bytes() const;

 private:
  // A thread's reused buffers: the decoded images of one batch image (four with mosaic). Fresh
  // memory costs a page fault per 4 KB, which dominated the first epoch.
  struct Scratch {
    cv::Mat parts[4];
  };
  class ImageArena;
  // A batch being made: its images are taken one at a time by whichever threads are free.
  struct Job;

  void work();
  std::shared_ptr<Job> start_job(std::unique_lock<std::mutex>& lock);
  std::shared_ptr<Job> open_job() const;  // the oldest with images nobody has taken
  void take_images(Job& job, Scratch& scratch);
  void make_image(Job& job, int j, Scratch& scratch, AugmentCounts& counts);
  void give(Batch batch);
  // The item's pixels: the cache's (kept until the loader goes), else decoded into `into`.
  const cv::Mat& decoded(size_t item, cv::Scalar& mean, cv::Mat& into);
  size_t item_of(uint64_t position);

  std::vector<LoaderItem> items_;
  LoaderOptions options_;
  std::vector<cv::Mat> cache_;  // empty: not cached; a cached image never changes or goes
  std::vector<cv::Scalar> means_;
  std::unique_ptr<ImageArena> arena_;    // the cached images' memory
  std::vector<Scratch> caller_scratch_;  // next()'s threads' own
  size_t cache_used_ = 0;
  mutable std::mutex cache_mutex_;
  std::map<uint64_t, std::vector<size_t>> orders_;  // epoch -> permutation
  std::mutex order_mutex_;

  mutable std::mutex mutex_;
  std::condition_variable ready_, wanted_;
  std::map<uint64_t, std::shared_ptr<Job>> jobs_;  // started, not all images made
  std::map<uint64_t, Batch> done_;
  Batch current_;
  std::vector<Batch> free_;  // batches given back, reused: a fresh 50 MB buffer per batch cost more
                             // than augmenting it
  uint64_t next_to_make_ = 0, next_to_give_ = 0;
  bool stopping_ = false;
  size_t made_by_caller_ = 0;
  std::exception_ptr failure_;
  std::vector<std::thread> workers_;
};

}  // namespace xyolo::dataset
