// Checkpoints: everything a run needs to continue exactly where it was (parameters, momentum,
// iteration, schedule, best validation mAP), in one file written through a temporary name.
//
// The file: the line "xyolo-checkpoint 1", one line of JSON (schemas/checkpoint.schema.json: the
// run's state and the list of tensors with their element counts), then the tensors' floats in that
// order, little-endian.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "xyolo/train/engine.h"

namespace xyolo::train {

struct RunState {
  int iteration = 0;  // updates done
  uint64_t images = 0;
  double avg_loss = -1;  // Darknet's running average; -1 before the first iteration
  double elapsed_s = 0;  // training time so far, over every resumed piece
  int planned = 0;       // 0 until the warm-up has planned the budget
  int burn_in = 0;
  std::vector<int> steps;
  double best_map = -1;  // best validation mAP@0.5 so far (-1: none evaluated)
  int best_iteration = 0;
  std::vector<std::pair<int, double>> validation_maps;  // (iteration, mAP@0.5)
};

nlohmann::json to_json(const RunState& state);
RunState run_state_from_json(const nlohmann::json& json);

void save_checkpoint(const std::string& path, Engine& engine, const RunState& state);

// Restores the engine's tensors and returns the state; throws std::runtime_error naming the file
// when it is not a checkpoint of this network (a tensor's count differs, or the file is short).
RunState load_checkpoint(const std::string& path, Engine& engine);

}  // namespace xyolo::train
