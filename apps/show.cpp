// xyolo show DATASET -o DIR: the dataset's boxes drawn on its images, for a person to check.
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "command.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/progress.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

struct ShowOptions {
  std::string dataset;
  std::string out;
  int limit = 0;
  bool quiet = false;
};

static int run_show(const ShowOptions& o) {
  const dataset::LoadedDataset loaded = dataset::load_darknet_dataset(o.dataset);
  const auto& images = loaded.data.images;
  const size_t count = o.limit > 0 ? std::min(images.size(), size_t(o.limit)) : images.size();
  fs::create_directories(o.out);
  std::vector<cv::Mat> sheet;
  dataset::Progress progress("show", count, o.quiet ? nullptr : &std::cerr);
  for (size_t i = 0; i < count; ++i) {
    const fs::path source = fs::path(images[i].images_dir) / images[i].name;
    cv::Mat image = cv::imread(source.string());
    if (image.empty()) throw std::runtime_error(source.string() + ": image cannot be decoded");
    dataset::draw_boxes(image, dataset::boxes_of(images[i], loaded.class_names),
                        loaded.class_names);
    dataset::write_image_atomically(
        (fs::path(o.out) / fs::path(images[i].name).filename()).replace_extension(".jpg").string(),
        image);
    if (sheet.size() < 16) sheet.push_back(image);
    progress.advance();
  }
  progress.finish();
  if (!sheet.empty())
    dataset::write_image_atomically(
        (fs::path(o.out) / "contact-sheet.png").string(),
        dataset::tile_images(sheet, 4, {sheet[0].cols * 320 / sheet[0].rows, 320}));
  std::cout << "drew " << count << " images into " << o.out << " (first 16 in contact-sheet.png)\n";
  return 0;
}

void add_show(CLI::App& app, Run& run) {
  auto o = std::make_shared<ShowOptions>();
  CLI::App* c = app.add_subcommand("show", "draw a Darknet dataset's boxes on its images");
  c->add_option("dataset", o->dataset, "Darknet dataset folder or obj.data")->required();
  c->add_option("-o,--out", o->out, "folder for the drawn images")->required();
  c->add_option("--limit", o->limit, "draw at most this many images (0: all)")
      ->capture_default_str();
  c->add_flag("--quiet", o->quiet, "no progress lines");
  c->callback([o, &run] { run = [o] { return run_show(*o); }; });
}

}  // namespace xyolo::apps
