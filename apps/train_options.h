// Options `xyolo train` and `xyolo loss-check` share: durations, intervals and loss criteria.
#pragma once

#include <string>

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
