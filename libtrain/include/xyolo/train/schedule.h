// The time budget's plan: how many iterations fit, and the cfg's learning-rate schedule laid onto
// them (the paper's 6,000 iterations with steps at 4,800 and 5,400 become 80% and 90% of the plan).
#pragma once

#include "xyolo/infer/network.h"

namespace xyolo::train {

// Iterations that fit: `done` plus the whole iterations of `seconds_per_iteration` that fit in
// `remaining_seconds` (at least done + 1, so a run always makes progress).
int iterations_in_budget(double remaining_seconds, double seconds_per_iteration, int done);

// The cfg's schedule for `planned` iterations: max_batches = planned; burn_in kept as an iteration
// count but capped at a sixth of the plan; each step at the same fraction of the plan as of the
// cfg's max_batches (unchanged when the cfg has no max_batches).
infer::NetOptions scale_schedule(const infer::NetOptions& cfg, int planned);

}  // namespace xyolo::train
