#include "xyolo/train/augment_from_cfg.h"

namespace xyolo::train {

extern const char* const kLightAugmentYaml;  // generated from examples/augment-light.yaml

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
  c.mosaic.probability = net.mosaic ? 0.5 : 0.0;  // AlexeyAB's coin per batch
  for (const auto& layer : network.layers())      // the last [yolo] wins
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get()))
      c.geometric.jitter = yolo->jitter, c.geometric.resize = yolo->resize;
  c.validate();
  return c;
}

dataset::AugmentConfig training_augment(const std::string& choice, const infer::Network& network) {
  if (choice.empty() || choice == "cfg") return augment_config_from(network);
  dataset::AugmentConfig c = choice == "light"
                                 ? dataset::parse_augment_config(kLightAugmentYaml, "light")
                                 : dataset::read_augment_config(choice);
  c.output.width = network.options().width, c.output.height = network.options().height;
  return c;
}

}  // namespace xyolo::train
