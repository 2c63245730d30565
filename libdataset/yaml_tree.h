// A YAML document as a small tree with line numbers, parsed with libyaml (private to libdataset).
// libyaml's event parser plus this tree reads the 500-image TORSO-21 sample in about 15 ms where
// yaml-cpp's YAML::Load took 117-220 ms on the same machine (see docs/benchmarks.md).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "xyolo/dataset/schema.h"

namespace xyolo::dataset {

struct YamlNode {
  enum class Kind { kScalar, kSequence, kMap };
  Kind kind = Kind::kScalar;
  std::string scalar;
  bool quoted = false;          // a quoted scalar is always a string ('True' is not a boolean)
  int line = 0;                 // 1-based
  std::vector<YamlNode> items;  // kSequence
  struct Entry;
  std::vector<Entry> entries;  // kMap, in document order

  // The value of `key` in a map, or nullptr.
  const YamlNode* find(const std::string& key) const;
  bool is_null() const;  // a plain empty, "~" or "null" scalar
};

struct YamlNode::Entry {
  std::string key;
  int line = 0;  // the key's line
  YamlNode value;
};

// Parses the first document of `text`; aliases are resolved to copies of their anchored node.
// Throws InputError naming `path` and the line of a syntax error.
YamlNode parse_yaml(const std::string& text, const std::string& path);

// The document as JSON for schema validation: plain scalars typed as PyYAML types them (true,
// 12, 1.5, null), quoted ones kept as strings.
nlohmann::json yaml_to_json(const YamlNode& node);
// The line of the value a schema problem's path names (the deepest node on the path that exists).
int yaml_line_of_path(const YamlNode* root, const std::vector<std::string>& path);
// "images.a.png.width", or "the document" for the root.
std::string yaml_path_text(const std::vector<std::string>& path);

// parse_yaml_config and yaml_line: public, in schema.h.

}  // namespace xyolo::dataset
