// xyolo augment DATASET -o OUT --copies K: K augmented copies of every train image (test images
// untouched) as a new Darknet dataset; --preview: a PNG grid of originals and augmented versions.
#include <cerrno>
#include <cstring>

#include <atomic>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "xyolo/dataset/augment.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/image_file.h"
#include "xyolo/dataset/progress.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct AugmentOptions {
  std::string dataset, out, config;
  int copies = 4;
  uint64_t seed = 1;
  bool preview = false;
  int rows = 4, columns = 5;
  int threads = 0;
  bool quiet = false;
};

static dataset::Export read_list(const std::string& path, const char* list) {
  dataset::ReadOptions read;
  read.darknet_lists = {list};
  return dataset::read_darknet(path, read);
}

static cv::Mat read_image(const dataset::ImageEntry& e) {
  const std::string path = (fs::path(e.images_dir) / e.name).string();
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error(path + ": image cannot be decoded");
  return image;
}

static int run_preview(const AugmentOptions& o, const dataset::AugmentConfig& config) {
  const dataset::LoadedDataset loaded = dataset::load_darknet_dataset(o.dataset);
  const std::string png = o.out.empty() ? "augment-preview.png" : o.out;
  const cv::Mat grid = dataset::augmentation_preview(loaded, config, o.rows, o.columns, o.seed);
  dataset::write_image_atomically(png, grid);
  const int rows = std::min<int>(o.rows, int(loaded.data.images.size()));
  std::cout << "wrote " << png << " (" << rows << " rows: original, then " << o.columns - 1
            << " augmented)\n";
  return 0;
}

static int run_offline(const AugmentOptions& o, const dataset::AugmentConfig& config) {
  if (o.copies < 1) throw std::invalid_argument("--copies must be at least 1");
  const dataset::LoadedDataset loaded = dataset::load_darknet_dataset(o.dataset);
  const dataset::Export train = read_list(o.dataset, "train"), test = read_list(o.dataset, "valid");
  const fs::path out = fs::absolute(o.out).lexically_normal();
  if (fs::exists(out)) throw std::runtime_error(out.string() + " exists: choose another -o");
  dataset::remove_leftovers_of_killed_runs(out.string());
  const fs::path scratch = dataset::temporary_sibling(out.string(), "augment");
  fs::create_directories(scratch);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } cleanup{scratch};

  dataset::PreparedDataset data;
  data.class_names = loaded.class_names;
  data.images.resize(train.images.size() * size_t(o.copies));
  dataset::AugmentCounts counts;
  std::mutex counts_mutex;
  dataset::Progress progress("augment", train.images.size(), o.quiet ? nullptr : &std::cerr);
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  auto work = [&] {
    for (size_t i; (i = next++) < train.images.size();) try {
        const auto& entry = train.images[i];
        const dataset::Sample sample{read_image(entry),
                                     dataset::boxes_of(entry, loaded.class_names)};
        const cv::Scalar mean = cv::mean(sample.image);
        for (int k = 0; k < o.copies; ++k) {
          std::mt19937_64 rng = dataset::augmentation_rng(o.seed, i, k);
          dataset::AugmentCounts mine;
          const dataset::Sample copy = dataset::augment(sample, config, rng, &mine, &mean);
          const std::string name =
              fs::path(entry.name).stem().string() + "_aug" + std::to_string(k) + ".jpg";
          const fs::path path = scratch / name;
          if (!cv::imwrite(path.string(), copy.image, {cv::IMWRITE_JPEG_QUALITY, 95}))
            throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
          dataset::PreparedImage& p = data.images[i * size_t(o.copies) + size_t(k)];
          p.name = name, p.source = path.string(), p.kind = dataset::ImageKind::kJpeg;
          p.width = copy.image.cols, p.height = copy.image.rows, p.boxes = copy.boxes,
          p.usable = true;
          p.group = fs::path(entry.name).stem().string(), p.where = entry.where;
          p.side = dataset::PreparedImage::Side::kTrain;
          std::lock_guard<std::mutex> lock(counts_mutex);
          counts += mine;
        }
        progress.advance();
      } catch (...) {
        failure = std::current_exception();
        next = train.images.size();
      }
  };
  std::vector<std::thread> pool;
  const int threads =
      o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  progress.finish();
  for (const auto& entry : test.images) {  // test images untouched
    dataset::PreparedImage p;
    p.name = entry.name.substr(entry.name.find('/') + 1);
    p.source = (fs::path(entry.images_dir) / entry.name).string();
    p.kind = dataset::inspect_image_bytes(dataset::read_file_bytes(p.source)).kind;
    p.width = entry.width, p.height = entry.height, p.group = "test", p.usable = true,
    p.where = entry.where;
    p.boxes = dataset::boxes_of(entry, loaded.class_names);
    p.side = dataset::PreparedImage::Side::kTest;
    data.images.push_back(p);
  }
  dataset::DatasetOptions options;
  options.progress = o.quiet ? nullptr : &std::cerr;
  dataset::Report report;
  dataset::write_darknet_dataset(data, out.string(), options, {}, report);
  std::cout << train.images.size() << " train images x " << o.copies << " copies, "
            << test.images.size() << " test images untouched; boxes " << counts.boxes_in << " -> "
            << counts.boxes_out << " (dropped: " << counts.dropped_invisible << " mostly outside, "
            << counts.dropped_tiny << " under 1 px)\nwrote " << o.out << "\n";
  return 0;
}

void add_augment(CLI::App& app, Run& run) {
  auto o = std::make_shared<AugmentOptions>();
  CLI::App* c = app.add_subcommand(
      "augment", "augmented copies of a dataset's train images, or a preview grid");
  c->add_option("dataset", o->dataset, "Darknet dataset folder or obj.data")->required();
  c->add_option("-o,--out", o->out, "output dataset folder (or the preview PNG with --preview)");
  c->add_option("--copies", o->copies, "augmented copies per train image")->capture_default_str();
  c->add_option("--config", o->config,
                "augmentation config, YAML (schemas/augment-config.schema.json)");
  c->add_option("--seed", o->seed, "the same seed gives the same copies")->capture_default_str();
  c->add_flag("--preview", o->preview,
              "write a PNG grid of originals and augmented versions instead");
  c->add_option("--rows", o->rows, "preview: images")->capture_default_str();
  c->add_option("--columns", o->columns, "preview: the original and columns - 1 augmented versions")
      ->capture_default_str();
  c->add_option("--threads", o->threads, "worker threads (0: all cores)")->capture_default_str();
  c->add_flag("--quiet", o->quiet, "no progress lines");
  c->callback([o, &run] {
    run = [o] {
      const dataset::AugmentConfig config =
          o->config.empty() ? dataset::AugmentConfig{} : dataset::read_augment_config(o->config);
      if (o->preview) return run_preview(*o, config);
      if (o->out.empty()) throw std::invalid_argument("give -o OUT for the augmented dataset");
      return run_offline(*o, config);
    };
  });
}

}  // namespace xyolo::apps
