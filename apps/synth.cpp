// xyolo synth -n N -o DIR: synthetic field scenes with an ImageTagger YAML export.
#include <iostream>

#include "command.h"
#include "xyolo/dataset/synth.h"

namespace xyolo::apps {

struct SynthOptions {
  dataset::SynthOptions synth;
  std::string out;
  std::string size = "416x320";
  bool quiet = false;
};

static int run_synth(SynthOptions o) {
  if (std::sscanf(o.size.c_str(), "%dx%d", &o.synth.width, &o.synth.height) != 2 ||
      o.synth.width < 32 || o.synth.height < 32)
    throw std::invalid_argument("--size " + o.size + ": expected WxH of at least 32x32");
  o.synth.progress = o.quiet ? nullptr : &std::cerr;
  dataset::write_synthetic_export(o.out, o.synth,
                                  dataset::FlatSceneRenderer(o.synth.width, o.synth.height));
  std::cout << "wrote " << o.synth.count << " scenes: " << o.out
            << "/annotations.yaml with images in " << o.out << "/images\n";
  return 0;
}

void add_synth(CLI::App& app, Run& run) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* c =
      app.add_subcommand("synth", "draw synthetic field scenes with an ImageTagger YAML export");
  c->add_option("-n,--count", o->synth.count, "number of scenes")->capture_default_str();
  c->add_option("-o,--out", o->out, "output folder (must not exist)")->required();
  c->add_option("--size", o->size, "image size WxH")->capture_default_str();
  c->add_option("--seed", o->synth.seed, "random seed: the same seed gives the same scenes")
      ->capture_default_str();
  c->add_option("--imagesets", o->synth.imagesets, "imagesets the scenes are spread over")
      ->capture_default_str();
  c->add_option("--threads", o->synth.threads, "worker threads (0: all cores)")
      ->capture_default_str();
  c->add_flag("--quiet", o->quiet, "no progress lines");
  c->callback([o, &run] { run = [o] { return run_synth(*o); }; });
}

}  // namespace xyolo::apps
