#include "xyolo/train/durations.h"

#include <algorithm>
#include <cstdio>
#include <regex>
#include <stdexcept>

namespace xyolo::train {

double parse_duration(const std::string& text, const std::string& option) {
  static const std::regex form(
      R"(^\s*(?:(\d+(?:\.\d+)?)h)?\s*(?:(\d+(?:\.\d+)?)m)?\s*(?:(\d+(?:\.\d+)?)s?)?\s*$)");
  std::smatch m;
  if (text.empty() || !std::regex_match(text, m, form) ||
      (!m[1].matched && !m[2].matched && !m[3].matched))
    throw std::invalid_argument(option + " " + text +
                                ": expected a duration such as 45m, 1h30m, 90s");
  const auto part = [&](int i) { return m[i].matched ? std::stod(m[i].str()) : 0.0; };
  return part(1) * 3600 + part(2) * 60 + part(3);
}

std::string duration_text(double seconds) {
  const int s = int(std::max(0.0, seconds) + .5);
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%dh%02dm", s / 3600, s / 60 % 60);
  else
    std::snprintf(text, sizeof text, "%dm%02ds", s / 60, s % 60);
  return text;
}

Every parse_every(const std::string& text, const std::string& option) {
  static const std::regex iterations(R"(^\s*(\d+)\s*it\s*$)");
  std::smatch m;
  if (std::regex_match(text, m, iterations)) return {0, std::stoi(m[1].str())};
  return {parse_duration(text, option), 0};
}

}  // namespace xyolo::train
