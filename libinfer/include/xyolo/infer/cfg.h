// Darknet's .cfg: [sections] of key=value lines, '#' and ';' comments. Values are read through
// typed getters that mark keys used, so a key nobody reads (a typo, a feature we lack) is an error
// naming its line instead of being silently ignored.
#pragma once

#include <string>
#include <vector>

namespace xyolo::infer {

struct CfgOption {
  std::string key;
  std::string value;
  int line = 0;
  mutable bool used = false;
};

class CfgSection {
 public:
  std::string type;  // "net", "convolutional", ...
  std::string file;
  int line = 0;
  std::vector<CfgOption> options;

  int get_int(const std::string& key, int fallback) const;
  float get_float(const std::string& key, float fallback) const;
  std::string get_string(const std::string& key, const std::string& fallback) const;
  std::vector<int> get_ints(const std::string& key) const;  // "1,2, 3"; empty when absent
  std::vector<float> get_floats(const std::string& key) const;
  bool has(const std::string& key) const;
  // Marks keys read by others (Darknet's training keys, for instance) as known without using them.
  void ignore(const std::vector<std::string>& keys) const;
  // Throws ModelError at the first key no getter read, listing the keys that were read.
  void check_all_used() const;

  // Throws ModelError naming this section's line.
  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void fail(const CfgOption& option, const std::string& message) const;

 private:
  const CfgOption* find(const std::string& key) const;
};

struct Cfg {
  std::string file;
  std::vector<CfgSection> sections;
};

// Parses cfg text; `file` names it in errors. Throws ModelError for lines outside a section or
// without '='.
Cfg parse_cfg(const std::string& text, const std::string& file);
Cfg read_cfg_file(const std::string& path);

}  // namespace xyolo::infer
