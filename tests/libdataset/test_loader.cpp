#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "xyolo/dataset/loader.h"

using namespace xyolo::dataset;

namespace {

// Items whose one box sits at a position that identifies the item.
std::vector<LoaderItem> items(int n, cv::Scalar colour = {40, 140, 40}) {
  std::vector<LoaderItem> out;
  for (int i = 0; i < n; ++i) {
    LoaderItem item;
    item.image = cv::Mat(120, 160, CV_8UC3, colour);
    item.boxes = {{0, 0.1 + 0.8 * i / n, 0.5, 0.1, 0.1}};
    out.push_back(item);
  }
  return out;
}

LoaderOptions quiet_options(int batch, int workers) {
  LoaderOptions o;
  o.batch = batch;
  o.workers = workers;
  o.augment = AugmentConfig{}.geometric_only();
  o.augment.geometric = {0, 0, 1, 1, 0.3};
  o.augment.output.width = 64, o.augment.output.height = 48;
  return o;
}

}  // namespace

TEST(BatchLoader, SameSeedSameBatchesWhateverTheWorkers) {
  LoaderOptions one = quiet_options(5, 1), three = quiet_options(5, 3);
  one.augment = three.augment = AugmentConfig::all_effects();
  one.augment.output.width = three.augment.output.width = 64;
  one.augment.output.height = three.augment.output.height = 48;
  BatchLoader a(items(7), one), b(items(7), three);
  for (int k = 0; k < 4; ++k) {
    const Batch x = a.next();
    const Batch& y = b.next();
    EXPECT_EQ(x.index, uint64_t(k));
    EXPECT_EQ(x.images, y.images) << "batch " << k;
    EXPECT_EQ(x.boxes, y.boxes) << "batch " << k;
    EXPECT_EQ(x.images.size(), size_t(5 * 3 * 64 * 48));
  }
}

// The consumer makes a batch itself when the workers are starved (or there are none), on one
// thread or several: the same batches, in the same order. Four workers at nice 19 beside it
// exercise the mixed case.
TEST(BatchLoader, BatchesTheConsumerMakesAreTheWorkersOnes) {
  LoaderOptions none = quiet_options(5, 0), niced = quiet_options(5, 4), two = quiet_options(5, 2);
  LoaderOptions none_on_three = quiet_options(5, 0);
  none.augment = none_on_three.augment = two.augment = niced.augment = AugmentConfig::all_effects();
  for (LoaderOptions* o : {&none, &none_on_three, &two, &niced})
    o->augment.output.width = 64, o->augment.output.height = 48;
  none_on_three.caller_threads = 3;
  niced.worker_nice = 19, niced.prefetch = 1, niced.caller_threads = 2;
  BatchLoader a(items(7), none), b(items(7), two), c(items(7), niced), d(items(7), none_on_three);
  for (int k = 0; k < 6; ++k) {
    const Batch x = a.next(), y = b.next(), z = c.next();
    const Batch& w = d.next();
    EXPECT_EQ(x.index, uint64_t(k));
    EXPECT_EQ(x.images, y.images) << "batch " << k;
    EXPECT_EQ(x.boxes, y.boxes) << "batch " << k;
    EXPECT_EQ(z.index, uint64_t(k));
    EXPECT_EQ(z.images, y.images) << "batch " << k;
    EXPECT_EQ(w.images, x.images) << "batch " << k << ", made on three threads";
    EXPECT_EQ(w.boxes, x.boxes) << "batch " << k << ", made on three threads";
    EXPECT_EQ(w.counts, x.counts) << "batch " << k << ", made on three threads";
  }
  EXPECT_EQ(a.made_by_caller(), 6u) << "no workers: every batch";
  EXPECT_EQ(d.made_by_caller(), 6u);
  EXPECT_THROW(BatchLoader(items(2), quiet_options(2, -1)), std::invalid_argument);
  LoaderOptions no_threads = quiet_options(2, 0);
  no_threads.caller_threads = 0;
  EXPECT_THROW(BatchLoader(items(2), no_threads), std::invalid_argument);
}

TEST(BatchLoader, RgbPlanesInZeroOneAndEveryItemOncePerEpoch) {
  BatchLoader loader(items(6, {0, 0, 255}), quiet_options(6, 2));  // pure red (BGR)
  for (int epoch = 0; epoch < 2; ++epoch) {
    const Batch& batch = loader.next();
    const size_t plane = 64 * 48;
    EXPECT_FLOAT_EQ(batch.images[0], 1.f) << "plane 0 is red";
    EXPECT_FLOAT_EQ(batch.images[2 * plane], 0.f) << "plane 2 is blue";
    std::set<double> seen;
    for (const auto& boxes : batch.boxes) {
      ASSERT_EQ(boxes.size(), 1u);
      seen.insert(std::round(boxes[0].cx * 1000));
    }
    EXPECT_EQ(seen.size(), 6u) << "a batch the size of the data holds every item once";
  }
}

// Files are decoded into each thread's reused buffers and, while the cache has room, copied into
// its blocks: the batches are those of the same pixels in memory, cached or not, over epochs.
TEST(BatchLoader, FilesGiveTheBatchesOfTheirPixelsCachedOrNot) {
  xyolo::testing::TempDir dir;
  std::vector<LoaderItem> files = items(6), pixels = items(6);
  cv::RNG noise(3);
  for (size_t i = 0; i < files.size(); ++i) {
    cv::Mat image(120 + 8 * int(i), 160, CV_8UC3);  // sizes differ: buffers are resized
    noise.fill(image, cv::RNG::UNIFORM, 0, 256);
    files[i].path = dir.str("image" + std::to_string(i) + (i % 2 ? ".png" : ".jpg"));
    files[i].image = cv::Mat();
    ASSERT_TRUE(cv::imwrite(files[i].path, image));
    pixels[i].image = cv::imread(files[i].path, cv::IMREAD_COLOR);
  }
  LoaderOptions some = quiet_options(4, 2), none = quiet_options(4, 0);
  some.augment = none.augment = AugmentConfig::all_effects();
  for (LoaderOptions* o : {&some, &none})
    o->augment.output.width = 64, o->augment.output.height = 48;
  some.cache_bytes = 3 * 160 * 160 * 3;  // room for any three of the six, never four
  none.caller_threads = 2;
  BatchLoader from_files(files, some), from_memory(pixels, none);
  for (int k = 0; k < 6; ++k) {
    const Batch x = from_files.next();
    const Batch& y = from_memory.next();
    EXPECT_EQ(x.images, y.images) << "batch " << k;
    EXPECT_EQ(x.boxes, y.boxes) << "batch " << k;
  }
  EXPECT_EQ(from_files.cached_images(), 3u);
}

TEST(BatchLoader, CacheIsBoundedAndErrorsReachTheConsumer) {
  LoaderOptions options = quiet_options(4, 2);
  options.cache_bytes = 2 * 120 * 160 * 3;  // room for two images
  BatchLoader small(items(4), options);
  small.next();
  EXPECT_EQ(small.cached_images(), 2u);
  EXPECT_EQ(small.cached_bytes(), size_t(2 * 120 * 160 * 3));
  options.cache_bytes = size_t(1) << 30;
  BatchLoader all(items(4), options);
  all.next();
  EXPECT_EQ(all.cached_images(), 4u);

  std::vector<LoaderItem> broken = items(2);
  broken[1].path = "/no/such/image.jpg";
  BatchLoader failing(broken, quiet_options(2, 1));
  EXPECT_THROW(failing.next(), std::runtime_error);
  EXPECT_THROW(BatchLoader({}, quiet_options(2, 1)), std::invalid_argument);
}

// Fewer images than a batch holds (a tiny dataset at batch 64): each batch spans many epochs and
// the workers make several at once; the sequence is the one worker's, each image once per epoch.
TEST(BatchLoader, BatchesLargerThanTheDataset) {
  LoaderOptions one = quiet_options(64, 1), two = quiet_options(64, 2);
  two.prefetch = 3;
  BatchLoader a(items(5), one), b(items(5), two);
  std::vector<int> sequence;  // boxes tell the items apart: cx = 0.1 + 0.16 i
  for (int k = 0; k < 6; ++k) {
    const Batch x = a.next();
    const Batch& y = b.next();
    EXPECT_EQ(x.boxes, y.boxes) << "batch " << k;
    for (const auto& boxes : x.boxes)
      sequence.push_back(int(std::lround((boxes[0].cx - 0.1) / 0.16)));
  }
  for (size_t epoch = 0; epoch + 1 < sequence.size() / 5; ++epoch) {
    std::vector<int> seen(5, 0);
    for (size_t j = 0; j < 5; ++j) ++seen[size_t(sequence[epoch * 5 + j])];
    EXPECT_EQ(seen, std::vector<int>(5, 1)) << "epoch " << epoch;
  }
}

// AlexeyAB's mosaic=1: a coin per batch; mosaic batches join four items per image, the same
// whatever the workers; without it the batches are those of a config that never heard of it.
TEST(BatchLoader, MosaicBatchesByACoinPerBatch) {
  LoaderOptions one = quiet_options(4, 1), three = quiet_options(4, 3), plain = quiet_options(4, 1);
  one.augment.mosaic.probability = three.augment.mosaic.probability = .5;
  BatchLoader a(items(7), one), b(items(7), three), c(items(7), plain);
  int mosaics = 0;
  for (int k = 0; k < 24; ++k) {
    const Batch x = a.next(), y = b.next();
    const Batch& z = c.next();
    EXPECT_EQ(x.images, y.images) << "batch " << k;
    EXPECT_EQ(x.boxes, y.boxes) << "batch " << k;
    if (x.counts.boxes_in == 4) {
      EXPECT_EQ(x.boxes, z.boxes) << "batch " << k << ": not a mosaic batch, as without mosaic";
      continue;
    }
    ++mosaics;
    size_t boxes = 0;
    for (const auto& image : x.boxes) boxes += image.size();
    EXPECT_EQ(x.counts.boxes_in, 4 * 4) << "four items per image";
    EXPECT_EQ(x.counts.boxes_out, int(boxes));
    EXPECT_NE(x.boxes, z.boxes) << "batch " << k;
  }
  EXPECT_GE(mosaics, 6) << "about half of 24";
  EXPECT_LE(mosaics, 18) << "about half of 24";
}

// Multi-scale training: each batch has the size output_size gives its index, the same whoever
// makes it, and its boxes are the ones the config's own size gives (normalised, so unchanged).
TEST(BatchLoader, EachBatchTakesTheSizeItsIndexIsGiven) {
  LoaderOptions sized = quiet_options(3, 2), fixed = quiet_options(3, 0);
  sized.output_size = [](uint64_t batch) {
    return batch % 2 ? cv::Size(96, 64) : cv::Size(32, 32);
  };
  BatchLoader a(items(5), sized), b(items(5), fixed);
  for (int k = 0; k < 4; ++k) {
    const Batch x = a.next();
    const Batch& y = b.next();
    const int w = k % 2 ? 96 : 32, h = k % 2 ? 64 : 32;
    EXPECT_EQ(x.width, w) << "batch " << k;
    EXPECT_EQ(x.height, h) << "batch " << k;
    EXPECT_EQ(x.images.size(), size_t(3 * 3 * w * h));
    EXPECT_EQ(y.width, 64) << "without output_size, the config's";
    EXPECT_EQ(y.height, 48);
    ASSERT_EQ(x.boxes.size(), y.boxes.size());
    for (size_t j = 0; j < x.boxes.size(); ++j) {  // placed in pixels: equal to rounding
      ASSERT_EQ(x.boxes[j].size(), y.boxes[j].size()) << "batch " << k << " image " << j;
      for (size_t b = 0; b < x.boxes[j].size(); ++b) {
        const LabelBox &p = x.boxes[j][b], &q = y.boxes[j][b];
        EXPECT_EQ(p.cls, q.cls);
        for (const auto& [u, v] : {std::pair{p.cx, q.cx}, {p.cy, q.cy}, {p.w, q.w}, {p.h, q.h}})
          EXPECT_NEAR(u, v, 1e-9) << "batch " << k << " image " << j;
      }
    }
  }
}
