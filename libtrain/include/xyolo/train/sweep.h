// Network sweeps pruned by early abort (issue 18): successive halving in the style of ASHA (Li et
// al., 2018) over trials that are normal `xyolo train` runs, each in its own folder.
//
//   SweepOptions o;
//   o.dataset = "data/";  o.space_file = "examples/sweeps/tiny.yaml";  o.out = "sweep/";
//   o.xyolo = "/usr/bin/xyolo";
//   SweepResult r = run_sweep(o);  // sweep/leaderboard.csv, sweep/report.html, sweep/winner/
//
// Every trial is planned for the whole budget from its start, so its learning-rate steps do not
// move; a rung pauses it (`xyolo train --stop-at`), a promotion continues it (`--resume`). A trial
// is promoted when its latest early-abort verdict is not "abort" and its best validation mAP ranks
// it in the rung's top `keep` share. The sweep folder:
//   sweep.json (schemas/sweep.schema.json): the space, the trials, each rung's promotions;
//   space.yaml: the space file as it was given;
//   trials/NNN/: the trial's run folder; cfgs/NNN.cfg: its cfg;
//   jobs/rung-R/NNN.sh: the command that runs trial NNN to rung R, writing jobs/rung-R/NNN.status
//   (its exit code) and logs/NNN.rung-R.log. Both executors run these same scripts: one after
//   another or N at once here, or as one Slurm array job per rung.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "xyolo/dataset/anchors.h"

namespace xyolo::train {

// A search space (schemas/sweep-space.schema.json). A parameter's name says what it sets:
//   network        the family member the trial starts from (its cfg and shipped base);
//   input          "WxH", the network's input size and shape;
//   augment        the train command's --augment (light, cfg, or a YAML file);
//   SECTION.KEY    KEY in every [SECTION] of the cfg (yolo.iou_loss, net.learning_rate);
//   SECTION.N.KEY  KEY in the N-th [SECTION], from 0 (convolutional.0.filters,
//                  convolutional.12.xnor);
//   KEY            the [net] section's KEY (learning_rate, burn_in, width).
struct SweepSpace {
  std::string file;             // for errors
  double budget_s = 0;          // each trial's full budget; or:
  int iterations = 0;           // a fixed count (deterministic, for tests and Slurm checks)
  int rungs = 3;                // stop points at 1/rungs, 2/rungs, ... of the budget
  double keep = 0.5;            // the share of a rung promoted to the next
  std::string search = "grid";  // every combination, or "random": `trials` draws
  int trials = 0;               // random search: how many
  uint64_t seed = 1;            // the draws' and every trial's training seed
  std::string network;          // the default member when no parameter names one
  bool from_scratch = false;    // do not start from the members' shipped bases
  std::string criteria;         // early-abort criteria "burn-in=L1,final=L2", or
  // Reference runs of the same recipe, by network ("" for every network): a member's loss scale
  // is its own (xyolo-paper ends its burn-in higher than xyolo-float).
  std::map<std::string, std::string> criteria_from;
  // The reference for a trial of `network`: its own, else the one for every network, else "".
  std::string criteria_from_for(const std::string& network) const;
  std::vector<std::pair<std::string, std::vector<std::string>>> parameters;  // in file order
  std::vector<int> parameter_lines;
};

// Reads and checks a space file; a bad key or value throws InputError at its line.
SweepSpace read_sweep_space(const std::string& path);
SweepSpace parse_sweep_space(const std::string& text, const std::string& file);

struct Trial {
  int id = 0;
  std::vector<std::pair<std::string, std::string>> values;  // parameter -> value, in space order
  std::string label() const;                                // "input=320x256 learning_rate=0.01"
};

// Grid: every combination, the last parameter varying fastest. Random: `trials` draws with
// the space's seed (the same list on every call).
std::vector<Trial> sample_trials(const SweepSpace& space);

// What a trial trains: its cfg for the dataset's classes, its network (whose shipped base it
// starts from) and the augmentation. An `anchors` parameter (a count) takes k-means anchors of
// box_fractions (the dataset's box sizes as fractions of the image) at the trial's input size.
// Throws InputError at the parameter's line for a section or index the cfg does not have, or an
// anchor count its boxes or heads cannot give.
struct TrialSetup {
  std::string cfg_text;
  std::string network;
  std::string augment;
};
TrialSetup trial_setup(const SweepSpace& space, const Trial& trial, int classes,
                       const std::vector<dataset::BoxSize>& box_fractions = {});

// What a trial has reached, read back from its folders.
struct TrialResult {
  int id = 0;
  std::string status;  // "pending", "paused", "finished", "aborted", "failed"
  int rung = -1;       // the last rung it ran (0-based)
  double validation_map = -1, test_map = -1;
  int iterations = 0;
  double seconds = 0;                        // training time, all rungs
  std::string verdict;                       // the latest early-abort verdict, or ""
  double latency_ms = 0, weights_bytes = 0;  // after the sweep, for the Pareto front
  bool pareto = false;
};

// The rung's successive-halving step: of the trials that ran rung `rung`, those not aborted or
// failed, best validation mAP first (ties by id), the top ceil(keep x ran) of them (at least 1).
std::vector<int> promote(const std::vector<TrialResult>& ran, double keep);

// A trial's name in the sweep folder: "003" (trials/003/, cfgs/003.cfg, jobs/rung-R/003.sh).
std::string trial_name(int id);

// The leaderboard's order: the furthest rung first, then the best validation mAP.
std::vector<const TrialResult*> leaderboard_order(const std::vector<TrialResult>& results);

// Marks the trials not dominated in (validation mAP up, latency down), among those not aborted
// and not failed.
void mark_pareto_front(std::vector<TrialResult>& results);

struct SweepOptions {
  std::string dataset;             // a Darknet dataset (folder or obj.data)
  std::string space_file;          // SPACE.yaml (with resume: the sweep's own copy)
  std::string out;                 // the sweep folder
  bool resume = false;             // continue the sweep in `out`, rerunning no finished trial
  std::string executor = "local";  // or "slurm"
  int parallel = 1;                // local: trials at once (cores split between them)
  int threads = 2;                 // cores of one trial
  std::string xyolo;               // the xyolo binary the trials run
  std::string models_dir;     // the shipped bases (examples/models); empty: trials from scratch
  std::string slurm_options;  // extra sbatch options, e.g. "--partition=gpu"
  std::ostream* progress = nullptr;
  const std::atomic<bool>* stop =
      nullptr;  // set by Ctrl-C: the trials checkpoint, the sweep returns
};

struct SweepResult {
  std::vector<Trial> trials;
  std::vector<TrialResult> results;
  int winner = -1;
  double seconds_spent = 0, seconds_full = 0;  // training time; every trial to its full budget
  int iterations_spent = 0, iterations_full = 0;
  // The share of seconds_full not spent (0 without a full figure).
  double saved() const { return seconds_full > 0 ? 1 - seconds_spent / seconds_full : 0; }
  std::string message;
};

SweepResult run_sweep(const SweepOptions& options);

// Writes SWEEP/report.html from the sweep's folder (the trials' loss curves and verdicts, the
// leaderboard, mAP against latency and size with the Pareto front).
void write_sweep_report(const SweepOptions& options, const SweepSpace& space,
                        const SweepResult& result);

}  // namespace xyolo::train
