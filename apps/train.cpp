// xyolo train DATASET -o RUN [--cfg xyolo.cfg] [--budget 45m | --iterations N]: trains inside the
// budget, checkpoints, keeps the best weights by validation mAP and exports the model folder.
#include <time.h>

#include <csignal>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "model_files.h"
#include "train_options.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/train/family.h"
#include "xyolo/train/trainer.h"
#include "xyolo/train/xyolo_cfg.h"

namespace xyolo::apps {

namespace {

struct TrainCommand {
  train::TrainOptions train;
  std::string budget, checkpoint_every = "2m", eval_every, criteria, criteria_from, network,
                      stop_at, size;
  std::vector<std::string> init_from;
  double margin = 1.1;
  bool quiet = false, from_scratch = false;
  bool threads_given = false;  // --threads on the command line (--resume keeps the run's otherwise)
};

int run_train(TrainCommand c) {
  train::TrainOptions& o = c.train;
  if (!c.budget.empty()) o.budget_s = parse_duration(c.budget, "--budget");
  if (o.budget_s > 0 && o.iterations > 0)
    throw std::invalid_argument("give --budget or --iterations, not both");
  o.checkpoint_every = parse_every(c.checkpoint_every, "--checkpoint-every");
  if (!c.eval_every.empty()) o.evaluate_every = parse_every(c.eval_every, "--eval-every");
  if (!c.stop_at.empty()) o.stop_at = parse_every(c.stop_at, "--stop-at");
  if (!c.criteria.empty() && !c.criteria_from.empty())
    throw std::invalid_argument("give --criteria or --criteria-from, not both");
  o.criteria = parse_criteria(c.criteria);
  o.criteria_source = c.criteria.empty() ? "the paper's" : "--criteria";
  if (!c.criteria_from.empty())
    o.criteria = criteria_from(c.criteria_from, c.margin, 1000, o.criteria_source);
  if (!c.init_from.empty()) {
    ModelOptions model;
    if (c.init_from.size() == 2)
      model.cfg = c.init_from[0], model.weights = c.init_from[1];
    else
      model.model = c.init_from[0];
    const ModelFiles files = resolve_model(model);
    o.init_cfg = files.cfg, o.init_weights = files.weights;
  }
  if (!o.resume && o.dataset.empty()) throw std::invalid_argument("give DATASET (or --resume)");
  if (o.resume && !c.threads_given) o.threads = 0;  // the run's own
  if (!c.network.empty() && !o.cfg.empty())
    throw std::invalid_argument("give --cfg or --network, not both");
  if (c.from_scratch && !c.init_from.empty())
    throw std::invalid_argument("give --from-scratch or --init-from, not both");
  if (!c.size.empty() && !o.cfg.empty())
    throw std::invalid_argument(
        "give --cfg or --size, not both (a cfg has its own width and height)");
  if (!o.resume && o.cfg.empty()) use_family_member(o, c.network, c.from_scratch, c.quiet, c.size);
  o.progress = c.quiet ? nullptr : &std::cerr;
  o.stop = catch_interrupts();
  const train::TrainResult r = train::train(o);
  std::signal(SIGINT, SIG_DFL);
  std::cout << r.message << "\n";
  if (r.outcome == "paused") {
    std::cout << "continue with: xyolo train --resume -o " << o.out << " [--stop-at LATER]\n";
    return 0;
  }
  if (r.outcome == "interrupted") {
    std::cout << "resume with: xyolo train --resume -o " << o.out << "\n";
    return 130;
  }
  return r.outcome == "aborted" ? 3 : 0;
}

}  // namespace

void add_train(CLI::App& app, Run& run) {
  auto c = std::make_shared<TrainCommand>();
  CLI::App* s = app.add_subcommand(
      "train", "train a detector on a Darknet dataset inside a time budget (exit 3: early abort)");
  s->add_option("dataset", c->train.dataset, "Darknet dataset (folder or obj.data)");
  s->add_option("-o,--out", c->train.out, "the run folder")->required();
  s->add_option("--cfg", c->train.cfg,
                "Darknet cfg (default: --network's, for the dataset's classes)");
  s->add_option("--network", c->network,
                "a member of the family (" + train::family_names() + "; default " +
                    train::default_member().name +
                    "): its cfg for the dataset's classes with the default recipe, from its "
                    "shipped base");
  s->add_option("--size", c->size,
                "the network's input WxH (default: xyolo-float about 352x448's pixels in the "
                "training images' shape, never above theirs; xyolo-paper 256x256)");
  s->add_flag("--from-scratch", c->from_scratch,
              "do not start from the network's shipped base (examples/models/NAME)");
  s->add_option("--budget", c->budget, "time budget, e.g. 45m: plans the iterations that fit");
  s->add_option("--iterations", c->train.iterations,
                "a fixed number of iterations (default: the cfg's max_batches)");
  s->add_flag("--resume", c->train.resume, "continue the run in --out from its checkpoint");
  s->add_option("--stop-at", c->stop_at,
                "pause, resumable, once the run has trained this long in all (e.g. 5m) or this "
                "many iterations (e.g. 300it); its plan stays the whole budget's");
  s->add_option("--init-from", c->init_from,
                "start from a model: its folder or model.json, or CFG WEIGHTS; layers whose "
                "shapes match are loaded")
      ->expected(1, 2);
  s->add_option(
      "--augment", c->train.augment_config,
      "augmentation: light (built in), cfg (the cfg's hue, saturation, exposure, jitter) or "
      "a YAML file; default: light for a --network, cfg for a --cfg");
  s->add_option("--seed", c->train.seed, "seed of initialisation, order and augmentation")
      ->capture_default_str();
  s->add_option("--threads", c->train.threads, "threads")->capture_default_str();
  s->add_option("--checkpoint-every", c->checkpoint_every, "checkpoint interval (e.g. 2m, 500it)")
      ->capture_default_str();
  s->add_option("--eval-every", c->eval_every,
                "validation interval (default: a twelfth of the budget, 30 s .. 5 min)");
  s->add_option("--validation-fraction", c->train.validation_fraction,
                "share of the train list held out for validation, by whole groups")
      ->capture_default_str();
  s->add_flag("--early-abort", c->train.early_abort,
              "stop a run predicted to fail with probability >= 0.95 (never during burn-in)");
  s->add_option("--criteria", c->criteria, "early-abort criteria burn-in=L1,final=L2");
  s->add_option("--criteria-from", c->criteria_from, "early-abort criteria from a known-good run");
  s->add_option("--margin", c->margin, "margin for --criteria-from")->capture_default_str();
  s->add_flag("--quiet", c->quiet, "no progress line");
  s->callback([c, s, &run] {
    c->threads_given = s->count("--threads") > 0;
    run = [c] { return run_train(*c); };
  });
}

}  // namespace xyolo::apps
