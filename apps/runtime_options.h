// Options every runtime command shares: --thresh, --nms, --max-detections, --threads, --json.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "model_files.h"

namespace xyolo::apps {

struct RuntimeOptions {
  float thresh = -1;        // -1: the manifest's, else 0.25
  float nms = -1;           // -1: the manifest's, else 0.45
  int max_detections = -1;  // -1: the manifest's, else 100; 0: no cap
  int threads = 1;
  bool json = false;
  infer::Thresholds thresholds(const ModelFiles& files) const {
    infer::Thresholds t = files.thresholds;
    if (thresh >= 0) t.confidence = thresh;
    if (nms >= 0) t.nms = nms;
    if (t.nms >= 1) t.max_detections = 0;  // --nms 1 asks for every box
    if (max_detections >= 0) t.max_detections = max_detections;
    return t;
  }
};

// `capped`: the command takes --max-detections (eval scores every box, so it does not).
inline void add_runtime_options(CLI::App& c, RuntimeOptions& o, bool capped = true) {
  c.add_option("--thresh", o.thresh, "confidence threshold (default 0.25 or the manifest's)");
  c.add_option("--nms", o.nms, "NMS IoU (default 0.45 or the manifest's; 1 keeps every box)");
  if (capped)
    c.add_option("--max-detections", o.max_detections,
                 "at most this many boxes a frame, the most confident (default 100 or the "
                 "manifest's; 0: no cap; --nms 1 turns it off)")
        ->check(CLI::NonNegativeNumber);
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
