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
  // A sixth of the plan, but not under 100 iterations (or the whole of a shorter plan): with the
  // default recipe's lr 0.01, 20-second runs whose burn-in was a sixth (4 and 13 iterations)
  // exploded at iterations 17 and 27.
  constexpr int kShortestBurnIn = 100;
  o.burn_in = std::min(cfg.burn_in, std::max(planned / 6, std::min(kShortestBurnIn, planned)));
  if (cfg.max_batches > 0)
    for (int& step : o.steps) step = int(std::lround(double(step) / cfg.max_batches * planned));
  return o;
}

}  // namespace xyolo::train
