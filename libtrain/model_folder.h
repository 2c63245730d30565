// The model folder a training run exports (private to libtrain): model.cfg, model.weights,
// obj.names and the manifest model.json (schemas/model.schema.json), built beside and renamed
// into place so that it is whole or absent. What changes with the manifest's format is here, not
// in the training loop.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "xyolo/infer/evaluate.h"
#include "xyolo/infer/network.h"

namespace xyolo::train {

// What the manifest says of the training that made the weights.
struct ModelProvenance {
  int iterations = 0, best_iteration = 0;
  uint64_t images = 0;
  double seconds = 0, validation_map50 = -1;
  std::string dataset;
  uint64_t seed = 0;
};

// The test split's figures for the manifest (null: no test images).
nlohmann::json test_metrics(const infer::Evaluation& e, size_t images);

// Writes `folder` from the run's cfg and weights files; net gives the input size and anchors.
void write_model_folder(const std::filesystem::path& folder, const std::filesystem::path& cfg,
                        const std::filesystem::path& weights, const infer::Network& net,
                        const std::vector<std::string>& class_names,
                        const ModelProvenance& provenance, const nlohmann::json& metrics);

}  // namespace xyolo::train
