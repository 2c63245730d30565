#include "xyolo/dataset/loader.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#ifdef __linux__
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "xyolo/dataset/image_file.h"

namespace xyolo::dataset {

// The cached images' memory, taken in large blocks that are never given back while the loader
// lives (nor are the images). On Linux the blocks ask for transparent huge pages: a fault per
// 2 MB instead of per 4 KB. In the first epoch of 1,066 608x800 frames, perf put 35% of the time
// in the kernel, most of it faulting in imread's fresh buffers; huge pages alone (glibc's
// hugetlb tunable) took the epoch from 4.9 to 4.0 ms per image (docs/benchmarks.md).
class BatchLoader::ImageArena {
 public:
  ~ImageArena() {
    for (void* block : blocks_) std::free(block);
  }
  unsigned char* allocate(size_t bytes) {
    bytes = (bytes + 63) / 64 * 64;
    if (blocks_.empty() || left_ < bytes) {
      const size_t size = std::max(kBlock, (bytes + kHuge - 1) / kHuge * kHuge);
      void* block = std::aligned_alloc(kHuge, size);
      if (!block) throw std::bad_alloc();
#ifdef __linux__
      madvise(block, size, MADV_HUGEPAGE);  // advice only: without it, 4 KB pages
#endif
      blocks_.push_back(block);
      next_ = static_cast<unsigned char*>(block), left_ = size;
    }
    unsigned char* out = next_;
    next_ += bytes, left_ -= bytes;
    return out;
  }

 private:
  static constexpr size_t kHuge = size_t(2) << 20, kBlock = size_t(64) << 20;
  std::vector<void*> blocks_;
  unsigned char* next_ = nullptr;
  size_t left_ = 0;
};

BatchLoader::BatchLoader(std::vector<LoaderItem> items, LoaderOptions options)
    : items_(std::move(items)),
      options_(std::move(options)),
      cache_(items_.size()),
      means_(items_.size()),
      arena_(std::make_unique<ImageArena>()) {
  if (items_.empty()) throw std::invalid_argument("the loader needs at least one image");
  if (options_.batch < 1 || options_.workers < 0 || options_.prefetch < 1 ||
      options_.caller_threads < 1)
    throw std::invalid_argument(
        "batch, prefetch and caller_threads must be at least 1, workers at least 0");
  options_.augment.validate();
  next_to_make_ = next_to_give_ = options_.first_batch;
  caller_scratch_.resize(size_t(options_.caller_threads));
  for (int w = 0; w < options_.workers; ++w) workers_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wanted_.notify_all();
  for (auto& t : workers_) t.join();
}

size_t BatchLoader::made_by_caller() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return made_by_caller_;
}

size_t BatchLoader::cached_images() const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  return size_t(
      std::count_if(cache_.begin(), cache_.end(), [](const cv::Mat& m) { return !m.empty(); }));
}

size_t BatchLoader::cached_bytes() const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  return cache_used_;
}

size_t BatchLoader::item_of(uint64_t position) {
  const uint64_t epoch = position / items_.size();
  std::lock_guard<std::mutex> lock(order_mutex_);
  auto it = orders_.find(epoch);
  if (it == orders_.end()) {
    std::vector<size_t> order(items_.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::mt19937_64 rng(options_.seed * 7919u + epoch);
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
    it = orders_.emplace(epoch, std::move(order)).first;
    // The batches being made span this many epochs at most (more than a few when there are fewer
    // images than a batch holds); older permutations go, never the one just made.
    const size_t keep = 4 + size_t(options_.batch) *
                                size_t(options_.workers + options_.prefetch + 1) / items_.size();
    while (orders_.size() > keep) {
      auto oldest = orders_.begin();
      if (oldest->first == epoch) ++oldest;
      orders_.erase(oldest);
    }
  }
  return it->second[position % items_.size()];
}

namespace {

// imdecode into the thread's own cv::Mat: imread's result would be fresh memory every time.
const cv::Mat& decode_file(const std::string& path, cv::Mat& into) {
  const std::vector<unsigned char> bytes = read_file_bytes(path);
  if (!bytes.empty()) cv::imdecode(bytes, cv::IMREAD_COLOR, &into);
  if (bytes.empty() || into.empty()) throw std::runtime_error(path + ": image cannot be decoded");
  return into;
}

}  // namespace

const cv::Mat& BatchLoader::decoded(size_t item, cv::Scalar& mean, cv::Mat& into) {
  {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (!cache_[item].empty()) {
      mean = means_[item];
      return cache_[item];
    }
  }
  const LoaderItem& source = items_[item];
  // In-memory items are their own pixels (into must not share them: a decode writes into it).
  const cv::Mat& image = source.path.empty() ? source.image : decode_file(source.path, into);
  mean = cv::mean(image);
  const size_t bytes = image.total() * image.elemSize();
  std::lock_guard<std::mutex> lock(cache_mutex_);
  if (cache_[item].empty() && cache_used_ + bytes <= options_.cache_bytes) {
    if (source.path.empty()) {
      cache_[item] = source.image;
    } else {
      cache_[item] = cv::Mat(image.size(), image.type(), arena_->allocate(bytes));
      image.copyTo(cache_[item]);
    }
    means_[item] = mean;
    cache_used_ += bytes;
  }
  return image;
}

struct BatchLoader::Job {
  uint64_t index = 0;
  AugmentConfig config;  // the batch's (its size under multi-scale)
  bool mosaics = false;
  Batch batch;
  std::atomic<int> next_image{0};  // the next image to take
  int finished = 0;                // images made, under mutex_
};

// With mutex_ held; releases it while the batch's buffers are prepared, so that a first 50 MB
// buffer's allocation holds nobody up. Its images can be taken once it is in jobs_.
std::shared_ptr<BatchLoader::Job> BatchLoader::start_job(std::unique_lock<std::mutex>& lock) {
  auto job = std::make_shared<Job>();
  job->index = next_to_make_++;
  if (!free_.empty()) job->batch = std::move(free_.back()), free_.pop_back();
  lock.unlock();
  job->config = options_.augment;
  if (options_.output_size) {
    const cv::Size size = options_.output_size(job->index);
    job->config.output.width = size.width, job->config.output.height = size.height;
  }
  Batch& batch = job->batch;
  batch.index = job->index;
  batch.width = job->config.output.width, batch.height = job->config.output.height;
  batch.images.resize(size_t(options_.batch) * 3 * size_t(batch.width) * size_t(batch.height));
  batch.boxes.assign(size_t(options_.batch), {});
  batch.counts = {};
  // AlexeyAB's mosaic is decided per batch; no draw at all without it, so that the sequence of
  // every other config stays as it was.
  const double mosaic = options_.augment.mosaic.probability;
  std::mt19937_64 batch_rng(options_.seed * 2654435761u + job->index);
  job->mosaics = mosaic > 0 && std::uniform_real_distribution<double>(0, 1)(batch_rng) < mosaic;
  lock.lock();
  jobs_.emplace(job->index, job);
  wanted_.notify_all();  // workers may join it
  ready_.notify_all();   // a next() may be waiting for it to start
  return job;
}

std::shared_ptr<BatchLoader::Job> BatchLoader::open_job() const {  // with mutex_ held
  for (const auto& [index, job] : jobs_)
    if (job->next_image.load() < options_.batch) return job;
  return nullptr;
}

// Each image has its own generator and its own slot, so the batch is the same whichever thread
// makes which image; only the counts are summed. The thread that makes the last image hands the
// batch over. Throws what making an image threw; the batch is then never finished.
void BatchLoader::take_images(Job& job, Scratch& scratch) {
  for (int j; (j = job.next_image++) < options_.batch;) {
    AugmentCounts counts;
    make_image(job, j, scratch, counts);
    std::lock_guard<std::mutex> lock(mutex_);
    job.batch.counts += counts;
    if (++job.finished == options_.batch) {
      done_.emplace(job.index, std::move(job.batch));
      jobs_.erase(job.index);
      ready_.notify_all();
    }
    if (stopping_) return;
  }
}

void BatchLoader::make_image(Job& job, int j, Scratch& scratch, AugmentCounts& counts) {
  const AugmentConfig& config = job.config;
  Batch& batch = job.batch;
  const size_t plane = size_t(config.output.width) * size_t(config.output.height);
  const uint64_t position = job.index * uint64_t(options_.batch) + uint64_t(j);
  const size_t item = item_of(position);
  cv::Scalar mean;
  const cv::Mat& image = decoded(item, mean, scratch.parts[0]);
  std::mt19937_64 rng(options_.seed * 1000003u + position);
  float* planes = batch.images.data() + size_t(j) * 3 * plane;
  if (!job.mosaics) {
    batch.boxes[size_t(j)] =
        augment_into({image, items_[item].boxes}, config, rng, planes, &counts, &mean);
    return;
  }
  // The image's own item first, then three at random (AlexeyAB draws each part's paths).
  Sample parts[4];
  cv::Scalar part_means[4];
  parts[0] = {image, items_[item].boxes}, part_means[0] = mean;
  for (int k = 1; k < 4; ++k) {
    const size_t other = size_t(rng() % items_.size());
    parts[k] = {decoded(other, part_means[k], scratch.parts[k]), items_[other].boxes};
  }
  const Sample* samples[4] = {&parts[0], &parts[1], &parts[2], &parts[3]};
  const cv::Scalar* means[4] = {&part_means[0], &part_means[1], &part_means[2], &part_means[3]};
  batch.boxes[size_t(j)] = mosaic_into(samples, means, config, rng, planes, &counts);
}

void BatchLoader::work() {
#ifdef __linux__
  if (options_.worker_nice > 0)  // this thread only: Linux gives each thread its own nice value
    setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), options_.worker_nice);
#endif
  Scratch scratch;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    std::shared_ptr<Job> job;
    wanted_.wait(lock, [&] {
      return stopping_ || failure_ || (job = open_job()) ||
             next_to_make_ < next_to_give_ + uint64_t(options_.prefetch);
    });
    if (stopping_ || failure_) return;
    if (!job) job = start_job(lock);
    lock.unlock();
    try {
      take_images(*job, scratch);
    } catch (...) {
      lock.lock();
      if (!failure_) failure_ = std::current_exception();
      ready_.notify_all();
      return;
    }
    lock.lock();
  }
}

// The workers run niced (loader.h) and starve when other work fills every core: two busy loops
// on this machine's two cores made the first batch take 30 s. So next() takes the images of the
// batch it wants that nobody has taken yet, at the caller's priority and on caller_threads (the
// step waits for them, so its cores are free), and then waits only for the images the workers
// are in the middle of.
const Batch& BatchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  const uint64_t index = next_to_give_;
  const auto ready = [&] { return failure_ || done_.count(index) > 0; };
  if (!ready()) {
    ready_.wait(lock, [&] { return ready() || jobs_.count(index) || next_to_make_ == index; });
    std::shared_ptr<Job> job;
    if (!ready()) job = jobs_.count(index) ? jobs_[index] : start_job(lock);
    if (job && job->next_image.load() < options_.batch) {
      ++made_by_caller_;
      lock.unlock();
      std::vector<std::exception_ptr> failures(caller_scratch_.size());
      const auto share = [&](size_t t) {
        try {
          take_images(*job, caller_scratch_[t]);
        } catch (...) {
          failures[t] = std::current_exception();
        }
      };
      std::vector<std::thread> helpers;
      for (size_t t = 1; t < caller_scratch_.size(); ++t) helpers.emplace_back(share, t);
      share(0);
      for (auto& helper : helpers) helper.join();
      lock.lock();
      for (const auto& failure : failures)
        if (failure && !failure_) failure_ = failure;
    }
    ready_.wait(lock, ready);
  }
  if (failure_) std::rethrow_exception(failure_);
  auto it = done_.find(index);
  Batch batch = std::move(it->second);
  done_.erase(it);
  give(std::move(batch));
  return current_;
}

void BatchLoader::give(Batch batch) {  // with mutex_ held
  if (!current_.images.empty()) free_.push_back(std::move(current_));
  current_ = std::move(batch);
  ++next_to_give_;
  wanted_.notify_all();
}

}  // namespace xyolo::dataset
