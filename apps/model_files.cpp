#include "model_files.h"
#include <cstdlib>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;

namespace xyolo::apps {

void add_model_options(CLI::App& c, ModelOptions& o, bool positional) {
  if (positional)
    c.add_option("model", o.model,
                 "model folder (model.cfg, model.weights, model.json) or a model.json");
  c.add_option("--cfg", o.cfg, "a Darknet cfg (with --weights, instead of MODEL)");
  c.add_option("--weights", o.weights, "a Darknet .weights file (with --cfg)");
  c.add_option("--names", o.names, "class names, one per line (with --cfg/--weights)");
}

namespace {

std::vector<std::string> read_names(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open names file");
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) names.push_back(line);
  return names;
}

ModelFiles from_manifest(const fs::path& manifest) {
  std::ifstream in(manifest);
  if (!in) throw std::runtime_error(manifest.string() + ": cannot open model manifest");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw std::runtime_error(manifest.string() + ": not JSON: " + e.what());
  }
  const auto problems = dataset::validate_against_schema(json, "model.schema.json");
  if (!problems.empty()) {
    std::string at;
    for (const auto& p : problems.front().path) at += (at.empty() ? "" : ".") + p;
    throw std::runtime_error(manifest.string() + ": not a model manifest: " +
                             (at.empty() ? "" : "at " + at + ": ") + problems.front().message);
  }
  ModelFiles files;
  files.manifest = manifest.string();
  const fs::path base = manifest.parent_path();
  // The manifest names files of its own folder: a copied model cannot point us elsewhere.
  for (auto [key, path] : {std::pair{"cfg", &files.cfg}, std::pair{"weights", &files.weights}}) {
    const std::string name = json[key].get<std::string>();
    *path = (base / name).lexically_normal().string();
    if (!dataset::path_inside(base.string(), *path))
      throw std::runtime_error(manifest.string() + ": " + key + " '" + name +
                               "' lies outside the model's folder " + base.string() +
                               ": a manifest names only files beside it");
  }
  files.names = json["classes"].get<std::vector<std::string>>();
  if (json.contains("thresholds")) {
    files.thresholds.confidence =
        json["thresholds"].value("confidence", files.thresholds.confidence);
    files.thresholds.nms = json["thresholds"].value("nms", files.thresholds.nms);
    files.thresholds.max_detections =
        json["thresholds"].value("max_detections", files.thresholds.max_detections);
  }
  const std::string sha = dataset::sha256_file(files.weights);
  if (sha != json["weights_sha256"].get<std::string>())
    throw std::runtime_error(
        files.weights + ": sha256 " + sha + " differs from " + manifest.string() +
        "'s weights_sha256: the weights are not the ones this manifest describes");
  return files;
}

}  // namespace

ModelFiles resolve_model(const ModelOptions& o) {
  ModelFiles files;
  if (!o.cfg.empty() || !o.weights.empty()) {
    if (o.cfg.empty() || o.weights.empty() || !o.model.empty())
      throw std::invalid_argument("give MODEL, or --cfg and --weights together");
    files.cfg = o.cfg;
    files.weights = o.weights;
    if (!o.names.empty()) files.names = read_names(o.names);
  } else if (o.model.empty()) {
    throw std::invalid_argument("give MODEL (a folder or model.json), or --cfg and --weights");
  } else if (fs::is_directory(o.model)) {
    const fs::path dir(o.model);
    if (fs::exists(dir / "model.json")) {
      files = from_manifest(dir / "model.json");
    } else {
      files.cfg = (dir / "model.cfg").string();
      files.weights = (dir / "model.weights").string();
      if (fs::exists(dir / "obj.names")) files.names = read_names((dir / "obj.names").string());
    }
  } else {
    files = from_manifest(o.model);
  }
  return files;
}

std::string shipped_models_dir() {
  if (const char* dir = std::getenv("XYOLO_MODELS"); dir && *dir) return dir;
  return XYOLO_MODELS_DIR;
}

}  // namespace xyolo::apps
