// The xYOLO cfg for a dataset: examples/xyolo.cfg (built in) with the dataset's class count, each
// YOLO head's filters = (classes + 5) x its masks, its anchors and input size.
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
  int classes = 2;
  std::vector<dataset::BoxSize> anchors;  // empty: the example's (robocup_ml + TORSO at 256x256)
  int width = 256, height = 256;
  XnorLayers xnor = XnorLayers::kPaper;
};

// examples/xyolo.cfg as it was built in.
std::string_view xyolo_example_cfg();

// Throws std::invalid_argument when classes < 1 or the anchor count is not the cfg's num (6).
std::string xyolo_cfg(const XyoloCfgOptions& options);

}  // namespace xyolo::train
