// xyolo stats DATASET: per-class counts, box sizes, and a PNG of where the boxes are.
#include <iostream>

#include "command.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/stats.h"

namespace xyolo::apps {

struct StatsOptions {
  std::string dataset;
  std::string png;
};

static int run_stats(const StatsOptions& o) {
  const dataset::LoadedDataset loaded = dataset::load_darknet_dataset(o.dataset);
  const dataset::DatasetStats stats = dataset::compute_stats(loaded.data, loaded.class_names);
  std::cout << stats.text();
  if (!o.png.empty()) {
    dataset::write_image_atomically(o.png, dataset::stats_chart(stats));
    std::cout << "wrote " << o.png << "\n";
  }
  return 0;
}

void add_stats(CLI::App& app, Run& run) {
  auto o = std::make_shared<StatsOptions>();
  CLI::App* c =
      app.add_subcommand("stats", "per-class counts, box size histogram, box position heatmap");
  c->add_option("dataset", o->dataset, "Darknet dataset folder or obj.data")->required();
  c->add_option("--png", o->png, "write the heatmap and histogram picture here (e.g. stats.png)");
  c->callback([o, &run] { run = [o] { return run_stats(*o); }; });
}

}  // namespace xyolo::apps
