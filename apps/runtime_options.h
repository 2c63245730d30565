// Options every runtime command shares: --thresh, --nms, --threads, --json.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "model_files.h"

namespace xyolo::apps {

struct RuntimeOptions {
  float thresh = -1;  // -1: the manifest's, else 0.25
  float nms = -1;     // -1: the manifest's, else 0.45
  int threads = 1;
  bool json = false;
  infer::Thresholds thresholds(const ModelFiles& files) const {
    infer::Thresholds t = files.thresholds;
    if (thresh >= 0) t.confidence = thresh;
    if (nms >= 0) t.nms = nms;
    return t;
  }
};

inline void add_runtime_options(CLI::App& c, RuntimeOptions& o) {
  c.add_option("--thresh", o.thresh, "confidence threshold (default 0.25 or the manifest's)");
  c.add_option("--nms", o.nms, "NMS IoU (default 0.45 or the manifest's; 1 keeps every box)");
  c.add_option("--threads", o.threads, "threads")->capture_default_str();
  c.add_flag("--json", o.json, "machine-readable output");
}

// The model's class names, or "0", "1", ... when it has none.
inline std::vector<std::string> class_names(const ModelFiles& files, int classes) {
  std::vector<std::string> names = files.names;
  for (int k = int(names.size()); k < classes; ++k) names.push_back(std::to_string(k));
  return names;
}

}  // namespace xyolo::apps
