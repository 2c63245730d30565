// The augmentation a run trains with: the cfg's keys onto libdataset's AugmentConfig (libdataset
// does not parse cfgs), a built-in preset, or a YAML file.
#pragma once

#include "xyolo/dataset/augment.h"
#include "xyolo/infer/network.h"

namespace xyolo::train {

// [net] hue, saturation, exposure (Darknet's semantics), width and height (the output size),
// letter_box (placement), flip (AlexeyAB: 1 = flip half the images, 0 = never); the last [yolo]
// layer's jitter, as both Darknets read it. Everything else keeps `base`'s values.
dataset::AugmentConfig augment_config_from(const infer::Network& network,
                                           dataset::AugmentConfig base = {});

// `choice`: "" or "cfg", the cfg's keys (above); "light", the built-in preset
// (examples/augment-light.yaml: jitter .1, mild colour, no blur, shadows or sunlight); otherwise a
// YAML file (schemas/augment-config.schema.json). The output is the network's input size.
dataset::AugmentConfig training_augment(const std::string& choice, const infer::Network& network);

}  // namespace xyolo::train
