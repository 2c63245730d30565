// Durations and intervals as people type them, for the commands and the sweep's space files.
#pragma once

#include <string>

#include "xyolo/train/trainer.h"

namespace xyolo::train {

// "45m", "1h30m", "90s", "2700" (seconds). Throws std::invalid_argument naming `option`.
double parse_duration(const std::string& text, const std::string& option);

// A duration, or "N it" / "Nit" iterations.
Every parse_every(const std::string& text, const std::string& option);

// For progress lines and messages: "12m05s", or "1h07m" from an hour on.
std::string duration_text(double seconds);

}  // namespace xyolo::train
