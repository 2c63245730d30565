// The early-abort verdict as one document, so that `xyolo loss-check --json` and a run's
// verdict.json cannot drift apart (they did: the criteria's source sat in two places).
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "xyolo/train/loss_curve.h"

namespace xyolo::train {

nlohmann::json verdict_document(const Verdict& v, const LossCurve& curve, const Criteria& criteria,
                                const std::string& criteria_source, int planned, int burn_in,
                                int first_step) {
  const bool predicted = v.prediction.sigma > 0;
  return {
      {"verdict", v.verdict},
      {"probability", v.probability},
      {"loss_at_burn_in_end",
       std::isfinite(v.loss_at_burn_in_end) ? nlohmann::json(v.loss_at_burn_in_end) : nullptr},
      {"predicted_final_loss",
       predicted ? nlohmann::json{v.prediction.low, v.prediction.mid, v.prediction.high} : nullptr},
      {"iterations_seen", v.iterations_seen},
      {"criteria",
       {{"burn_in", criteria.burn_in_loss},
        {"final", criteria.final_loss},
        {"source", criteria_source}}},
      {"planned", planned},
      {"burn_in", burn_in},
      {"first_step", std::max(0, first_step)},
      {"reason", v.reason},
      {"unreadable_lines", curve.unreadable_lines}};
}

}  // namespace xyolo::train
