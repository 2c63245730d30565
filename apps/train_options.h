// Options `xyolo train` and `xyolo loss-check` share: durations, intervals and loss criteria.
#pragma once

#include <string>

#include <atomic>
#include "xyolo/train/loss_curve.h"

#include "xyolo/train/trainer.h"

namespace xyolo::apps {

// "45m", "1h30m", "90s", "2700" (seconds). Throws std::invalid_argument naming the option.
double parse_duration(const std::string& text, const std::string& option);

// A duration, or "N it" / "Nit" iterations.
train::Every parse_every(const std::string& text, const std::string& option);

// "burn-in=L1,final=L2" over the paper's defaults (burn-in=6, final=1.5).
train::Criteria parse_criteria(const std::string& text);

// --criteria-from RUN: a run folder (its loss.csv and run.json) or a log; margin x its average loss
// at the end of burn-in and at its end. `source` says which, for the report.
train::Criteria criteria_from(const std::string& run, double margin, int default_burn_in,
                              std::string& source);

}  // namespace xyolo::apps

namespace xyolo::apps {

// A family member's cfg for the dataset's classes (o.dataset), the default recipe's augmentation,
// and its shipped base to start from (unless from_scratch, or o.init_weights is set already).
// `network` empty: the default member.
void use_family_member(train::TrainOptions& o, const std::string& network, bool from_scratch,
                       bool quiet);

// Installs the Ctrl-C handler: the first Ctrl-C sets the flag returned (a run checkpoints and
// stops); another one 2 s or more later kills as usual.
const std::atomic<bool>* catch_interrupts();

}  // namespace xyolo::apps
