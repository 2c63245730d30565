#include "model_folder.h"

#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/infer/layer.h"

namespace fs = std::filesystem;

namespace xyolo::train {

nlohmann::json test_metrics(const infer::Evaluation& e, size_t images) {
  nlohmann::json metrics = {{"split", "test"},          {"images", images},
                            {"map50", e.map},           {"precision", e.precision},
                            {"recall", e.recall},       {"f1", e.f1},
                            {"avg_iou", e.average_iou}, {"per_class", nlohmann::json::array()}};
  for (const auto& c : e.per_class)
    metrics["per_class"].push_back({{"name", c.name}, {"ap50", c.ap}, {"truths", c.truths}});
  return metrics;
}

void write_model_folder(const fs::path& folder, const fs::path& cfg, const fs::path& weights,
                        const infer::Network& net, const std::vector<std::string>& class_names,
                        const ModelProvenance& provenance, const nlohmann::json& metrics) {
  const fs::path building = folder.string() + ".tmp";
  fs::remove_all(building);
  fs::create_directories(building);
  fs::copy_file(cfg, building / "model.cfg");
  fs::copy_file(weights, building / "model.weights");
  std::string names;
  for (const auto& n : class_names) names += n + "\n";
  dataset::write_file_atomically((building / "obj.names").string(), names);
  std::vector<float> anchors;
  for (const auto& layer : net.layers())
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get())) anchors = yolo->anchors;
  nlohmann::json manifest = {
      {"version", 1},
      {"cfg", "model.cfg"},
      {"weights", "model.weights"},
      {"weights_sha256", dataset::sha256_file((building / "model.weights").string())},
      {"classes", class_names},
      {"input",
       {{"width", net.options().width},
        {"height", net.options().height},
        {"letterbox", net.options().letter_box}}},
      {"anchors", anchors},
      {"thresholds", {{"confidence", .25}, {"nms", .45}, {"max_detections", 100}}},
      {"training",
       {{"iterations", provenance.iterations},
        {"images", provenance.images},
        {"seconds", provenance.seconds},
        {"best_iteration", provenance.best_iteration},
        {"validation_map50", provenance.validation_map50},
        {"dataset", provenance.dataset},
        {"seed", provenance.seed}}}};
  if (!metrics.is_null()) manifest["metrics"] = metrics;
  dataset::write_file_atomically((building / "model.json").string(), manifest.dump(2) + "\n");
  fs::remove_all(folder);
  fs::rename(building, folder);
}

}  // namespace xyolo::train
