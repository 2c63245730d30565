// The online loader standalone: augmented 256x256 batches of 64 from in-memory 608x800 sources,
// every effect at probability 1 and default strength, 2 workers. Prints images/s (median of 3
// timed runs of 20 batches), checks the outputs differ from their plainly resized sources, and
// reports the cache's memory per 1,000 source images.
// With a CFG, its augmentation as `xyolo train` maps it (the cfg's keys over AugmentConfig's
// defaults) instead of every effect at probability 1.
// Usage: bench_loader [workers] [opencv_threads] [CFG]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "xyolo/dataset/loader.h"
#include "xyolo/dataset/synth.h"
#include "xyolo/infer/network.h"
#include "xyolo/train/augment_from_cfg.h"

using namespace xyolo::dataset;

int main(int argc, char** argv) {
  const int workers = argc > 1 ? std::atoi(argv[1]) : 2;
  cv::setNumThreads(argc > 2 ? std::atoi(argv[2]) : 1);  // the workers are the parallelism
  std::vector<LoaderItem> items;
  std::mt19937_64 rng(1);
  const FlatSceneRenderer renderer(608, 800);
  for (int i = 0; i < 200; ++i) {
    LoaderItem item;
    item.image = renderer.render(rng).image;
    item.boxes = {{0, .3 + .002 * i, .6, .05, .04}, {1, .7, .7, .02, .02}};
    items.push_back(item);
  }
  LoaderOptions options;
  options.batch = 64;
  options.workers = workers;
  options.augment = AugmentConfig::all_effects();
  if (argc > 3)
    options.augment =
        xyolo::train::augment_config_from(xyolo::infer::Network::from_cfg_file(argv[3]));
  BatchLoader loader(items, options);
  for (int i = 0; i < 4; ++i) loader.next();  // every source decoded and cached

  // Outputs differ from the plain stretch of their source (checked on one batch).
  int unchanged = 0;
  {
    LoaderOptions plain = options;
    plain.augment = AugmentConfig{}.geometric_only();
    plain.augment.geometric = {0, 0, 1, 1, 0};
    BatchLoader reference(items, plain);
    BatchLoader augmented(items, options);
    const Batch a = augmented.next();
    const Batch& b = reference.next();
    const size_t image = size_t(3) * 256 * 256;
    for (int j = 0; j < options.batch; ++j) {
      double diff = 0;
      for (size_t k = 0; k < image; ++k)
        diff += std::abs(a.images[j * image + k] - b.images[j * image + k]);
      unchanged += diff / double(image) < 0.01;
    }
  }
  std::vector<double> rates;
  for (int run = 0; run < 3; ++run) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 20; ++i) loader.next();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rates.push_back(20.0 * options.batch / seconds);
  }
  std::sort(rates.begin(), rates.end());
  std::printf(
      "%s; workers %d, opencv threads %d: %.0f augmented images/s (median of 3 runs: %.0f %.0f "
      "%.0f)\n",
      argc > 3 ? "the cfg's augmentation" : "every effect", workers, cv::getNumThreads(), rates[1],
      rates[0], rates[1], rates[2]);
  std::printf("outputs equal to their plainly resized source: %d of %d\n", unchanged,
              options.batch);
  std::printf("cache: %zu images, %.1f MiB per 1,000 608x800 sources\n", loader.cached_images(),
              double(loader.cached_bytes()) / double(loader.cached_images()) * 1000 / (1 << 20));
  return unchanged == 0 ? 0 : 1;
}
