// xyolo sweep DATASET --space SPACE.yaml -o SWEEP: a search over networks and recipes, each trial a
// normal `xyolo train` run, paused at rungs and promoted by successive halving (libtrain/sweep.h).
#include <unistd.h>

#include <climits>
#include <csignal>
#include <iostream>

#include "command.h"
#include "model_files.h"
#include "train_options.h"
#include "xyolo/train/sweep.h"

namespace xyolo::apps {

namespace {

// This very binary, so that the trials run the xyolo that runs the sweep.
std::string this_binary() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
  return n > 0 ? std::string(path, size_t(n)) : "xyolo";
}

struct SweepCommand {
  train::SweepOptions sweep;
  bool quiet = false;
};

int run_sweep_command(SweepCommand c) {
  train::SweepOptions& o = c.sweep;
  if (!o.resume && (o.dataset.empty() || o.space_file.empty()))
    throw std::invalid_argument("give DATASET and --space SPACE.yaml (or --resume -o SWEEP)");
  o.xyolo = this_binary();
  o.models_dir = shipped_models_dir();
  o.progress = c.quiet ? nullptr : &std::cerr;
  o.stop = catch_interrupts();
  const train::SweepResult r = train::run_sweep(o);
  std::signal(SIGINT, SIG_DFL);
  std::cout << r.message << "\n";
  if (r.message.rfind("interrupted", 0) == 0) return 130;
  return r.winner >= 0 ? 0 : 3;
}

}  // namespace

void add_sweep(CLI::App& app, Run& run) {
  auto c = std::make_shared<SweepCommand>();
  CLI::App* s = app.add_subcommand(
      "sweep", "search networks and recipes: trials pruned by early abort and successive halving");
  s->add_option("dataset", c->sweep.dataset, "Darknet dataset (folder or obj.data)");
  s->add_option(
      "--space", c->sweep.space_file,
      "the search space, a YAML file (schemas/sweep-space.schema.json; examples/sweeps/)");
  s->add_option("-o,--out", c->sweep.out, "the sweep folder")->required();
  s->add_flag("--resume", c->sweep.resume,
              "continue the sweep in --out; finished trials are not run again");
  s->add_option("--executor", c->sweep.executor, "local, or slurm (one array job per rung)")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  s->add_option("--parallel", c->sweep.parallel,
                "trials at once (local; with slurm, the array's limit)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s->add_option("--threads", c->sweep.threads, "cores of each trial")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s->add_option("--slurm-options", c->sweep.slurm_options,
                "more sbatch options, e.g. \"--partition=cpu --time=1:00:00\"");
  s->add_flag("--quiet", c->quiet, "no progress lines");
  s->callback([c, &run] { run = [c] { return run_sweep_command(*c); }; });
}

}  // namespace xyolo::apps
