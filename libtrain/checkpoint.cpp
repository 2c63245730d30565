#include "xyolo/train/checkpoint.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/schema.h"

namespace xyolo::train {

namespace {
const char* const kMagic = "xyolo-checkpoint 1";
}

nlohmann::json to_json(const RunState& s) {
  nlohmann::json maps = nlohmann::json::array();
  for (const auto& [iteration, map] : s.validation_maps) maps.push_back({iteration, map});
  return {
      {"iteration", s.iteration}, {"images", s.images},     {"avg_loss", s.avg_loss},
      {"elapsed_s", s.elapsed_s}, {"planned", s.planned},   {"burn_in", s.burn_in},
      {"steps", s.steps},         {"best_map", s.best_map}, {"best_iteration", s.best_iteration},
      {"validation_maps", maps}};
}

RunState run_state_from_json(const nlohmann::json& j) {
  RunState s;
  s.iteration = j.at("iteration");
  s.images = j.at("images");
  s.avg_loss = j.at("avg_loss");
  s.elapsed_s = j.at("elapsed_s");
  s.planned = j.at("planned");
  s.burn_in = j.at("burn_in");
  s.steps = j.at("steps").get<std::vector<int>>();
  s.best_map = j.at("best_map");
  s.best_iteration = j.at("best_iteration");
  for (const auto& m : j.at("validation_maps")) s.validation_maps.emplace_back(m[0], m[1]);
  return s;
}

void save_checkpoint(const std::string& path, Engine& engine, const RunState& state) {
  nlohmann::json header = {{"state", to_json(state)}, {"tensors", nlohmann::json::array()}};
  size_t floats = 0;
  const auto tensors = engine.state_tensors();
  for (const auto& t : tensors) {
    header["tensors"].push_back(
        {{"layer", t.layer}, {"name", t.name}, {"count", t.values->size()}});
    floats += t.values->size();
  }
  std::string bytes = std::string(kMagic) + "\n" + header.dump() + "\n";
  size_t at = bytes.size();
  bytes.resize(at + floats * sizeof(float));
  for (const auto& t : tensors) {
    std::memcpy(&bytes[at], t.values->data(), t.values->size() * sizeof(float));
    at += t.values->size() * sizeof(float);
  }
  dataset::write_file_atomically(path, bytes);
}

RunState load_checkpoint(const std::string& path, Engine& engine) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open checkpoint");
  std::string magic, line;
  std::getline(in, magic);
  if (magic != kMagic) throw std::runtime_error(path + ":1: not an xyolo checkpoint");
  std::getline(in, line);
  const nlohmann::json header = nlohmann::json::parse(line, nullptr, false);
  if (header.is_discarded() ||
      !dataset::validate_against_schema(header, "checkpoint.schema.json").empty())
    throw std::runtime_error(path + ":2: the checkpoint's header is not valid");
  const auto tensors = engine.state_tensors();
  const auto& listed = header["tensors"];
  if (listed.size() != tensors.size())
    throw std::runtime_error(path + ": a checkpoint of another network (" +
                             std::to_string(listed.size()) + " tensors, this one has " +
                             std::to_string(tensors.size()) + ")");
  for (size_t k = 0; k < tensors.size(); ++k) {
    const size_t count = listed[k]["count"];
    if (count != tensors[k].values->size() || listed[k]["layer"] != tensors[k].layer ||
        listed[k]["name"] != tensors[k].name)
      throw std::runtime_error(path + ": a checkpoint of another network (layer " +
                               std::to_string(tensors[k].layer) + " " + tensors[k].name + ")");
  }
  for (const auto& t : tensors)
    if (!in.read(reinterpret_cast<char*>(t.values->data()),
                 std::streamsize(t.values->size() * sizeof(float))))
      throw std::runtime_error(path + ": the checkpoint ends early (layer " +
                               std::to_string(t.layer) + " " + t.name + ")");
  if (in.peek() != std::char_traits<char>::eof())
    throw std::runtime_error(path + ": bytes left over after the last tensor");
  return run_state_from_json(header["state"]);
}

}  // namespace xyolo::train
