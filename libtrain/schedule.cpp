#include "xyolo/train/schedule.h"

#include <algorithm>
#include <cmath>

namespace xyolo::train {

int iterations_in_budget(double remaining_seconds, double seconds_per_iteration, int done) {
  if (!(seconds_per_iteration > 0)) return done + 1;
  const double more = std::floor(std::max(0.0, remaining_seconds) / seconds_per_iteration);
  return done + std::max(1, int(std::min(more, 1e9)));
}

infer::NetOptions scale_schedule(const infer::NetOptions& cfg, int planned) {
  infer::NetOptions o = cfg;
  o.max_batches = planned;
  o.burn_in = std::min(cfg.burn_in, planned / 6);
  if (cfg.max_batches > 0)
    for (int& step : o.steps) step = int(std::lround(double(step) / cfg.max_batches * planned));
  return o;
}

}  // namespace xyolo::train
