#include "xyolo/train/augment_from_cfg.h"

namespace xyolo::train {

dataset::AugmentConfig augment_config_from(const infer::Network& network,
                                           dataset::AugmentConfig c) {
  const infer::NetOptions& net = network.options();
  c.output.width = net.width;
  c.output.height = net.height;
  c.output.placement =
      net.letter_box ? dataset::Placement::kLetterbox : dataset::Placement::kStretch;
  c.photometric.hue = net.hue;
  c.photometric.saturation = net.saturation;
  c.photometric.exposure = net.exposure;
  c.geometric.flip = net.flip ? 0.5 : 0.0;
  for (const auto& layer : network.layers())  // the last [yolo] wins
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get()))
      c.geometric.jitter = yolo->jitter;
  c.validate();
  return c;
}

}  // namespace xyolo::train
