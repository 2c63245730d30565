// A network's cfg for a dataset: examples/xyolo.cfg (built in) or another YOLO v3 cfg, with the
// dataset's class count, each YOLO head's filters = (classes + 5) x its masks, its anchors and
// input size.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "xyolo/dataset/anchors.h"

namespace xyolo::train {

// Which convolutions are XNOR: the paper's m, n, o and p ("paper"); m, n and o with the first
// head's output layer p float ("float-p", what Debian's darknet can train); none ("none").
enum class XnorLayers { kPaper, kFloatP, kNone };

struct XyoloCfgOptions {
  std::string base;  // the cfg text to adapt; empty: examples/xyolo.cfg
  int classes = 2;
  std::vector<dataset::BoxSize> anchors;  // empty: the base's (the example's: robocup_ml + TORSO)
  int width = 256, height = 256;
  XnorLayers xnor = XnorLayers::kPaper;
};

// examples/xyolo.cfg as it was built in.
std::string_view xyolo_example_cfg();

// The anchor count of a cfg: num= of its first [yolo] (0 when it has none).
int anchor_count(std::string_view cfg);

// Sets KEY= in the `index`-th [section] (-1: every one), adding the line after the section's
// header where it has none. Returns the number of sections changed.
int set_cfg_key(std::string& cfg, const std::string& section, int index, const std::string& key,
                const std::string& value);

// Anchors of another count than the base's num (xYOLO: 6) are shared evenly among its [yolo] heads,
// the head that held the larger anchors taking the larger ones. Throws std::invalid_argument when
// classes < 1 or the heads cannot share the count evenly. XnorLayers::kPaper keeps the base's own
// xnor=1 lines; kFloatP drops the first head's.
std::string xyolo_cfg(const XyoloCfgOptions& options);

}  // namespace xyolo::train
