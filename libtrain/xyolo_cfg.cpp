#include "xyolo/train/xyolo_cfg.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace xyolo::train {

extern const char* const kXyoloExampleCfg;  // generated from examples/xyolo.cfg

std::string_view xyolo_example_cfg() {
  return kXyoloExampleCfg;
}

namespace {

std::string trimmed_key(const std::string& line) {
  const size_t eq = line.find('=');
  if (eq == std::string::npos) return "";
  std::string key = line.substr(0, eq);
  key.erase(key.find_last_not_of(" \t") + 1);
  return key;
}

std::string anchors_text(const std::vector<dataset::BoxSize>& anchors) {
  std::string text;
  for (const auto& a : anchors)
    text += (text.empty() ? "" : ",  ") + std::to_string(std::max(1L, std::lround(a.w))) + "," +
            std::to_string(std::max(1L, std::lround(a.h)));
  return text;
}

void drop_xnor(std::vector<std::string>& lines) {
  lines.erase(std::remove(lines.begin(), lines.end(), std::string("xnor=1")), lines.end());
}

int first_mask(const std::vector<std::string>& yolo_section) {
  for (const auto& line : yolo_section)
    if (trimmed_key(line) == "mask") return std::stoi(line.substr(line.find('=') + 1));
  return 0;
}

// Another anchor count shared among the heads: `anchors` / heads each, the head that held the
// base's larger anchors taking the larger ones (masks index anchors sorted by area, smallest
// first). Rewrites num= and mask= of every [yolo]; the heads' filters follow from the masks.
void share_anchors(std::vector<std::vector<std::string>>& sections, int anchors) {
  std::vector<size_t> heads;
  for (size_t s = 0; s < sections.size(); ++s)
    if (!sections[s].empty() && sections[s][0] == "[yolo]") heads.push_back(s);
  const int count = int(heads.size());
  if (count == 0 || anchors % count != 0)
    throw std::invalid_argument("the network's " + std::to_string(count) +
                                " [yolo] heads cannot share " + std::to_string(anchors) +
                                " anchors: give a multiple of " + std::to_string(count));
  std::vector<size_t> by_size = heads;
  std::stable_sort(by_size.begin(), by_size.end(), [&](size_t a, size_t b) {
    return first_mask(sections[a]) < first_mask(sections[b]);
  });
  const int each = anchors / count;
  for (int rank = 0; rank < count; ++rank) {
    std::string mask;
    for (int k = rank * each; k < (rank + 1) * each; ++k)
      mask += (mask.empty() ? "" : ",") + std::to_string(k);
    for (auto& line : sections[by_size[size_t(rank)]]) {
      if (trimmed_key(line) == "mask") line = "mask = " + mask;
      if (trimmed_key(line) == "num") line = "num=" + std::to_string(anchors);
    }
  }
}

}  // namespace

int anchor_count(std::string_view cfg) {
  std::istringstream in{std::string(cfg)};
  bool in_yolo = false;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '[') in_yolo = line.rfind("[yolo]", 0) == 0;
    if (in_yolo && trimmed_key(line) == "num") return std::stoi(line.substr(line.find('=') + 1));
  }
  return 0;
}

int set_cfg_key(std::string& cfg, const std::string& section, int index, const std::string& key,
                const std::string& value) {
  std::vector<std::string> lines;
  std::stringstream in(cfg);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const auto trimmed = [](const std::string& s) {
    const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  const auto names_section = [&](const std::string& header) {
    const std::string name = header.substr(1, header.size() - 2);
    return name == section || (section == "net" && name == "network");
  };
  // Each matching section's header line and its key line (or -1), in order.
  std::vector<std::pair<size_t, long>> found;
  bool inside = false;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = trimmed(lines[i]);
    if (!line.empty() && line.front() == '[' && line.back() == ']') {
      inside = names_section(line);
      if (inside) found.push_back({i, -1});
    } else if (inside && trimmed_key(line) == key) {
      found.back().second = long(i);
    }
  }
  int changed = 0;
  for (size_t n = found.size(); n-- > 0;) {  // from the end, so that insertions keep indices
    if (index >= 0 && int(n) != index) continue;
    if (found[n].second >= 0)
      lines[size_t(found[n].second)] = key + "=" + value;
    else
      lines.insert(lines.begin() + long(found[n].first) + 1, key + "=" + value);
    ++changed;
  }
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  cfg = out;
  return changed;
}

std::string xyolo_cfg(const XyoloCfgOptions& o) {
  if (o.classes < 1) throw std::invalid_argument("a cfg needs at least one class");
  const std::string base = o.base.empty() ? std::string(xyolo_example_cfg()) : o.base;
  // Sections as lists of lines, so a head's output convolution can be found from its [yolo].
  std::vector<std::vector<std::string>> sections(1);
  std::istringstream in{base};
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '[') sections.emplace_back();
    sections.back().push_back(line);
  }
  if (!o.anchors.empty() && int(o.anchors.size()) != anchor_count(base))
    share_anchors(sections, int(o.anchors.size()));
  bool first_head = true;
  for (size_t s = 0; s < sections.size(); ++s) {
    auto& lines = sections[s];
    if (lines.empty()) continue;
    const std::string name = lines[0];
    for (auto& line : lines) {
      const std::string key = trimmed_key(line);
      if (name == "[net]" && key == "width") line = "width=" + std::to_string(o.width);
      if (name == "[net]" && key == "height") line = "height=" + std::to_string(o.height);
      if (name == "[yolo]" && key == "classes") line = "classes=" + std::to_string(o.classes);
      if (name == "[yolo]" && key == "anchors" && !o.anchors.empty())
        line = "anchors = " + anchors_text(o.anchors);
    }
    if (name == "[convolutional]" && o.xnor == XnorLayers::kNone) drop_xnor(lines);
    if (name != "[yolo]") continue;
    int masks = 0;
    for (const auto& line : lines)
      if (trimmed_key(line) == "mask") masks = 1 + int(std::count(line.begin(), line.end(), ','));
    size_t head = s;  // the convolution before the [yolo] (comment-only sections skipped)
    while (head > 0 && sections[--head][0] != "[convolutional]") {
    }
    for (auto& line : sections[head])
      if (trimmed_key(line) == "filters")
        line = "filters=" + std::to_string((o.classes + 5) * masks);
    if (first_head && o.xnor == XnorLayers::kFloatP) drop_xnor(sections[head]);
    first_head = false;
  }
  std::string text;
  for (const auto& lines : sections)
    for (const auto& line : lines) text += line + "\n";
  return text;
}

}  // namespace xyolo::train
