// The cfg's augmentation keys onto libdataset's AugmentConfig (libdataset does not parse cfgs).
#pragma once

#include "xyolo/dataset/augment.h"
#include "xyolo/infer/network.h"

namespace xyolo::train {

// [net] hue, saturation, exposure (Darknet's semantics), width and height (the output size),
// letter_box (placement), flip (AlexeyAB: 1 = flip half the images, 0 = never); the last [yolo]
// layer's jitter, as both Darknets read it. Everything else keeps `base`'s values.
dataset::AugmentConfig augment_config_from(const infer::Network& network,
                                           dataset::AugmentConfig base = {});

}  // namespace xyolo::train
