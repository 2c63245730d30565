// xyolo anchors DATASET -n 6 --size 256x256: k-means anchors (1 - IoU) for a dataset, and
// xyolo init-cfg DATASET -o xyolo.cfg: the xYOLO cfg for its classes with those anchors.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command.h"
#include "dataset_options.h"
#include "train_options.h"
#include "xyolo/dataset/anchors.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/train/family.h"
#include "xyolo/train/xyolo_cfg.h"

namespace xyolo::apps {

namespace {

struct AnchorOptions {
  std::string dataset, size = "256x256", out, xnor, network;
  int count = 6;  // anchors: -n; init-cfg --anchors (0: the network's own count)
  uint64_t seed = 1;
  bool default_anchors = false;
};

std::string read_network_cfg(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the network's cfg");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Every box of the train list, stretched to the network size as training sees it.
dataset::Anchors dataset_anchors(const AnchorOptions& o, int width, int height, int count) {
  dataset::ReadOptions read;
  read.darknet_lists = {"train"};
  return dataset::kmeans_anchors(
      dataset::box_sizes_at(dataset::read_darknet(o.dataset, read), width, height), count, o.seed);
}

int run_anchors(const AnchorOptions& o) {
  const auto [width, height] = parse_size(o.size);
  const dataset::Anchors a = dataset_anchors(o, width, height, o.count);
  std::string text;
  for (const auto& s : a.anchors)
    text += (text.empty() ? "" : ",  ") + std::to_string(std::lround(s.w)) + "," +
            std::to_string(std::lround(s.h));
  std::printf("anchors = %s\naverage IoU = %.2f%% (%d anchors at %dx%d)\n", text.c_str(),
              100 * a.average_iou, o.count, width, height);
  return 0;
}

int run_init_cfg(const AnchorOptions& o) {
  const auto [width, height] = parse_size(o.size);
  // A family member by name (the default recipe's keys included), or a cfg file to adapt.
  const train::FamilyMember* member =
      o.network.empty()                    ? &train::default_member()
      : train::is_family_member(o.network) ? &train::family_member(o.network)
      : std::filesystem::exists(o.network) ? nullptr
                                           : &train::family_member(o.network);  // throws
  train::XyoloCfgOptions cfg;
  cfg.base = member ? std::string(train::xyolo_example_cfg()) : read_network_cfg(o.network);
  const int own_count = train::anchor_count(cfg.base);
  if (own_count < 1) throw std::invalid_argument(o.network + ": no [yolo] layer with num=");
  const int count = o.count > 0 ? o.count : own_count;
  dataset::ReadOptions read;
  read.darknet_lists = {"train"};
  cfg.classes = int(dataset::class_names_of(dataset::read_darknet(o.dataset, read)).size());
  cfg.width = width, cfg.height = height;
  train::FamilyMember adapted{member ? member->name : o.network,
                              member ? member->xnor : train::XnorLayers::kPaper};
  if (!o.xnor.empty())
    adapted.xnor = o.xnor == "none"      ? train::XnorLayers::kNone
                   : o.xnor == "float-p" ? train::XnorLayers::kFloatP
                                         : train::XnorLayers::kPaper;
  const char* xnor_names[] = {"paper", "float-p", "none"};
  double iou = -1;
  if (!o.default_anchors) {
    const dataset::Anchors a = dataset_anchors(o, width, height, count);
    cfg.anchors = a.anchors, iou = a.average_iou;
  }
  if (member) {
    dataset::write_file_atomically(o.out, train::member_cfg(adapted, cfg));
  } else {
    cfg.xnor = adapted.xnor;
    dataset::write_file_atomically(o.out, train::xyolo_cfg(cfg));
  }
  std::printf("%s: %s for %d classes at %dx%d, XNOR layers %s, %s\n", o.out.c_str(),
              adapted.name.c_str(), cfg.classes, width, height, xnor_names[int(adapted.xnor)],
              iou < 0 ? "the example's anchors"
                      : ("anchors from the dataset (average IoU " +
                         std::to_string(int(100 * iou + .5)) + "%)")
                            .c_str());
  return 0;
}

}  // namespace

void add_anchors(CLI::App& app, Run& run) {
  auto o = std::make_shared<AnchorOptions>();
  CLI::App* c = app.add_subcommand("anchors", "k-means anchors (1 - IoU) for a Darknet dataset");
  c->add_option("dataset", o->dataset, "Darknet dataset (folder or obj.data)")->required();
  c->add_option("-n", o->count, "number of anchors")->capture_default_str();
  c->add_option("--size", o->size, "network input, WIDTHxHEIGHT")->capture_default_str();
  c->add_option("--seed", o->seed, "k-means seed")->capture_default_str();
  c->callback([o, &run] { run = [o] { return run_anchors(*o); }; });

  auto i = std::make_shared<AnchorOptions>();
  CLI::App* s = app.add_subcommand(
      "init-cfg", "write an xYOLO cfg for a dataset: its classes, filters and anchors");
  s->add_option("dataset", i->dataset, "Darknet dataset (folder or obj.data)")->required();
  s->add_option("-o,--out", i->out, "the cfg to write")->required();
  s->add_option("--size", i->size, "network input, WIDTHxHEIGHT")->capture_default_str();
  s->add_option("--xnor", i->xnor,
                "XNOR layers: paper (m-p), float-p (m-o), none (default: the network's own)")
      ->check(CLI::IsMember({"paper", "float-p", "none"}));
  s->add_option("--network", i->network,
                "a member of the family (" + train::family_names() + "; default " +
                    train::default_member().name +
                    ", with xyolo train's default recipe) or a YOLO v3 cfg to adapt");
  s->add_flag("--default-anchors", i->default_anchors, "keep the network's own anchors");
  i->count = 0;
  s->add_option(
       "--anchors", i->count,
       "how many anchors, shared evenly among the heads (default: the network's own count)")
      ->check(CLI::PositiveNumber)
      ->excludes("--default-anchors");
  s->add_option("--seed", i->seed, "k-means seed")->capture_default_str();
  s->callback([i, &run] { run = [i] { return run_init_cfg(*i); }; });
}

}  // namespace xyolo::apps
