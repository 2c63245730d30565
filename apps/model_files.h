// Where a model's files are: a folder (model.cfg, model.weights, model.json), a manifest, or a bare
// --cfg/--weights pair as Darknet users have it.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xyolo/infer/detector.h"

namespace xyolo::apps {

struct ModelOptions {
  std::string model;  // folder or model.json
  std::string cfg, weights, names;
};

void add_model_options(CLI::App& command, ModelOptions& options,
                       bool model_required_positional = true);

struct ModelFiles {
  std::string cfg, weights;
  std::vector<std::string> names;  // from the manifest, --names, else "0", "1", ...
  infer::Thresholds thresholds;    // the manifest's defaults
  std::string manifest;            // the model.json read, "" for a bare cfg/weights pair
};

// Checks the manifest against schemas/model.schema.json and the weights against its sha256.
ModelFiles resolve_model(const ModelOptions& options);

// The folder of the shipped base models (examples/models/NAME/): $XYOLO_MODELS, else the source
// tree's examples/models, as built in.
std::string shipped_models_dir();

}  // namespace xyolo::apps
