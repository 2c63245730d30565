// Options `xyolo train` and `xyolo loss-check` share: durations, intervals and loss criteria.
#pragma once

#include <string>
#include <utility>

#include <atomic>
#include "xyolo/train/loss_curve.h"

#include "xyolo/train/durations.h"
#include "xyolo/train/trainer.h"

namespace xyolo::apps {

using train::parse_duration;
using train::parse_every;

// "burn-in=L1,final=L2" over the paper's defaults (burn-in=6, final=1.5).
train::Criteria parse_criteria(const std::string& text);

// --criteria-from RUN: a run folder (its loss.csv and run.json) or a log; margin x its average loss
// at the end of burn-in and at its end. `source` says which, for the report.
train::Criteria criteria_from(const std::string& run, double margin, int default_burn_in,
                              std::string& source);

}  // namespace xyolo::apps

namespace xyolo::apps {

// A family member's cfg for the dataset's classes (o.dataset) at `size` (WxH, parse_size's forms;
// empty: the member's own, train::member_input from the training images), the default recipe's
// augmentation, and its shipped base to start from (unless from_scratch, or o.init_weights is set
// already). `network` empty: the default member.
void use_family_member(train::TrainOptions& o, const std::string& network, bool from_scratch,
                       bool quiet, const std::string& size = "");

// Installs the Ctrl-C handler: the first Ctrl-C sets the flag returned (a run checkpoints and
// stops); another one 2 s or more later kills as usual.
const std::atomic<bool>* catch_interrupts();

}  // namespace xyolo::apps
