#include "xyolo/infer/cfg.h"

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "xyolo/infer/error.h"

namespace xyolo::infer {
namespace {

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

}  // namespace

const CfgOption* CfgSection::find(const std::string& key) const {
  for (const CfgOption& o : options)
    if (o.key == key) return o.used = true, &o;
  return nullptr;
}

bool CfgSection::has(const std::string& key) const {
  return find(key) != nullptr;
}

void CfgSection::fail(const std::string& message) const {
  throw ModelError(file, line, "[" + type + "] " + message);
}

void CfgSection::fail(const CfgOption& o, const std::string& message) const {
  throw ModelError(file, o.line, "[" + type + "] " + o.key + "=" + o.value + ": " + message);
}

int CfgSection::get_int(const std::string& key, int fallback) const {
  const CfgOption* o = find(key);
  if (!o) return fallback;
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(o->value.c_str(), &end, 10);
  if (o->value.empty() || *end || errno || value < INT_MIN || value > INT_MAX)
    fail(*o, "expected an integer");
  return int(value);
}

float CfgSection::get_float(const std::string& key, float fallback) const {
  const CfgOption* o = find(key);
  if (!o) return fallback;
  char* end = nullptr;
  const float value = std::strtof(o->value.c_str(), &end);
  if (o->value.empty() || *end) fail(*o, "expected a number");
  return value;
}

std::string CfgSection::get_string(const std::string& key, const std::string& fallback) const {
  const CfgOption* o = find(key);
  return o ? o->value : fallback;
}

std::vector<float> CfgSection::get_floats(const std::string& key) const {
  std::vector<float> values;
  const CfgOption* o = find(key);
  if (!o) return values;
  std::stringstream list(o->value);
  for (std::string item; std::getline(list, item, ',');) {
    item = trim(item);
    char* end = nullptr;
    const float v = std::strtof(item.c_str(), &end);
    if (item.empty() || *end) fail(*o, "expected a comma-separated list of numbers");
    values.push_back(v);
  }
  return values;
}

std::vector<int> CfgSection::get_ints(const std::string& key) const {
  std::vector<int> values;
  for (float v : get_floats(key)) {
    // The range check first: converting a float outside int's range is undefined.
    if (!(v >= -2147483648.f && v < 2147483648.f) || v != float(int(v)))
      fail(*find(key), "expected a comma-separated list of integers");
    values.push_back(int(v));
  }
  return values;
}

void CfgSection::ignore(const std::vector<std::string>& keys) const {
  for (const std::string& k : keys) find(k);
}

void CfgSection::check_all_used() const {
  for (const CfgOption& o : options) {
    if (o.used) continue;
    std::string known;
    for (const CfgOption& k : options)
      if (k.used) known += (known.empty() ? "" : ", ") + k.key;
    fail(o, "unknown key for [" + type + "] (keys read here: " + (known.empty() ? "none" : known) +
                ")");
  }
}

Cfg parse_cfg(const std::string& text, const std::string& file) {
  Cfg cfg;
  cfg.file = file;
  std::istringstream lines(text);
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++number;
    line = trim(line);
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      if (line.back() != ']') throw ModelError(file, number, "section header without ']': " + line);
      CfgSection section;
      section.type = trim(line.substr(1, line.size() - 2));
      section.file = file;
      section.line = number;
      cfg.sections.push_back(section);
      continue;
    }
    const size_t equals = line.find('=');
    if (equals == std::string::npos)
      throw ModelError(file, number, "expected key=value, got '" + line + "'");
    if (cfg.sections.empty())
      throw ModelError(file, number, "key=value before the first [section]");
    // Darknet strips all whitespace from option lines; so do we.
    std::string key, value;
    for (char c : line.substr(0, equals))
      if (c != ' ' && c != '\t') key += c;
    for (char c : line.substr(equals + 1))
      if (c != ' ' && c != '\t') value += c;
    for (const CfgOption& o : cfg.sections.back().options)
      if (o.key == key)
        throw ModelError(
            file, number,
            "key '" + key + "' repeated (first on line " + std::to_string(o.line) + ")");
    cfg.sections.back().options.push_back({key, value, number});
  }
  if (cfg.sections.empty()) throw ModelError(file, 0, "no [sections]: not a Darknet cfg");
  return cfg;
}

Cfg read_cfg_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path, 0, "cannot open cfg");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_cfg(text.str(), path);
}

}  // namespace xyolo::infer
