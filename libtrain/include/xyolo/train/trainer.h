// A training run: a Darknet dataset and cfg in, a run folder out, inside a time budget.
//
//   TrainOptions o;
//   o.dataset = "data/";  o.cfg = "xyolo.cfg";  o.out = "run/";  o.budget_s = 45 * 60;
//   TrainResult r = train(o);
//
// The run folder: train.cfg (the cfg trained), run.json (schemas/run.schema.json), loss.csv (a row
// per iteration), chart.png, checkpoint.bin (schemas/checkpoint.schema.json), last.weights,
// best.weights (by validation mAP@0.5), model/ (model.cfg, model.weights = best.weights,
// obj.names, model.json with the test-split metrics) and, when the early abort stopped the run,
// verdict.json and loss-check.png.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>

#include "xyolo/train/loss_curve.h"

namespace xyolo::train {

// An interval given in seconds, or in iterations (for tests and fixed schedules).
struct Every {
  double seconds = 0;
  int iterations = 0;  // used when > 0
};

struct TrainOptions {
  std::string dataset;     // Darknet dataset folder or obj.data
  std::string cfg;         // the cfg to train
  std::string cfg_text;    // its text instead, when cfg is empty (e.g. from xyolo_cfg())
  std::string cfg_source;  // what run.json says the cfg came from (default: cfg)
  std::string out;         // the run folder; must not exist or be empty unless resuming
  double budget_s = 0;     // > 0: plan the iterations that fit and stop on time
  int iterations = 0;      // > 0 (without budget): this many; neither: the cfg's max_batches
  bool resume = false;     // continue the run in `out` (its run.json and checkpoint)
  std::string init_cfg, init_weights;  // --init-from: copy matching layers of this model
  std::string augment_config;  // "light", a YAML file or "" (the cfg's keys): training_augment()
  uint64_t seed = 1;
  int threads = 2;  // with resume, 0: the run's own (a different count changes the numbers)
  Every checkpoint_every{120, 0};
  // {0, 0}: a resumed run's own, else a twelfth of the budget (30 s .. 5 min).
  Every evaluate_every{0, 0};
  double validation_fraction = 0.1;  // with resume: the run's own
  // Decoded training images kept in memory. 2 GiB keeps 10,000 640x480 sources at 416x416 under
  // 4 GiB of peak RSS (docs/benchmarks.md) and every image of robocup_ml's 573 listed twice.
  size_t cache_bytes = size_t(2) << 30;
  bool early_abort = false;
  // Judge the curve at every validation after burn-in and show the verdict (progress line,
  // verdict.json, loss-check.png) without stopping, unless early_abort.
  bool show_verdict = false;
  Criteria criteria;                            // for the early abort
  std::string criteria_source = "the paper's";  // what run.json and verdict.json say of them
  std::ostream* progress = nullptr;             // the one-line progress display (nullptr: silent)
  const std::atomic<bool>* stop = nullptr;      // set (e.g. by Ctrl-C): checkpoint and return
  // > 0: pause once the run (across resumes) has trained this long or this many iterations,
  // checkpointed, with its model folder as it stands; --resume continues it. The plan stays the
  // whole budget's, so a paused and continued run takes its learning-rate steps where an
  // uninterrupted one would (a sweep's rungs).
  Every stop_at{0, 0};
};

struct TrainResult {
  // "finished", "budget" (stopped on time), "interrupted", "aborted", "paused" (at stop_at)
  std::string outcome;
  int iterations = 0, planned = 0;
  double avg_loss = 0, best_map = -1, test_map = -1, elapsed_s = 0;
  std::string message;  // one line for people: what happened and where the model is
};

// Loss NaN or exploding: training stopped at once, the last checkpoint kept.
class TrainingDiverged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

TrainResult train(const TrainOptions& options);

}  // namespace xyolo::train
