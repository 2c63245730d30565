// xyolo export MODEL --format onnx [-o FILE.onnx] [--decode]: the model as an ONNX file that OpenCV
// DNN, OpenVINO and TensorRT run with its XNOR layers right; the model's manifest records it.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "model_files.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"
#ifdef XYOLO_HAVE_ONNX
#include "xyolo/infer/onnx_export.h"
#endif

namespace fs = std::filesystem;

namespace xyolo::apps {

struct ExportOptions {
  ModelOptions model;
  std::string format = "onnx";
  std::string output;  // default: model.onnx beside the manifest, or the cfg with .onnx
  bool decode = false;
  bool quiet = false;
};

#ifdef XYOLO_HAVE_ONNX

static std::string default_output(const ModelFiles& files) {
  if (!files.manifest.empty())
    return (fs::path(files.manifest).parent_path() / "model.onnx").string();
  return fs::path(files.cfg).replace_extension(".onnx").string();
}

static nlohmann::json tensor_json(const infer::OnnxTensor& t) {
  return {{"name", t.name}, {"shape", t.shape}, {"layout", t.layout}};
}

// Adds the export to model.json: file (relative to the manifest), sha256, opset, tensors.
static void record_in_manifest(const std::string& manifest, const std::string& onnx_file,
                               const infer::OnnxGraph& graph, bool decode) {
  std::ifstream in(manifest);
  nlohmann::json json = nlohmann::json::parse(in);
  const fs::path base = fs::absolute(manifest).parent_path();
  nlohmann::json outputs = nlohmann::json::array();
  for (const auto& t : graph.outputs) outputs.push_back(tensor_json(t));
  json["onnx"] = {{"file", fs::absolute(onnx_file).lexically_relative(base).string()},
                  {"sha256", dataset::sha256_file(onnx_file)},
                  {"opset", graph.opset},
                  {"decoded", decode},
                  {"input", tensor_json(graph.input)},
                  {"outputs", outputs}};
  const auto problems = dataset::validate_against_schema(json, "model.schema.json");
  if (!problems.empty())
    throw std::logic_error(manifest + ": the manifest with its ONNX entry fails the schema: " +
                           problems.front().message);
  dataset::write_file_atomically(manifest, json.dump(2) + "\n");
}

static int run_export(const ExportOptions& o) {
  const ModelFiles files = resolve_model(o.model);
  infer::Network net = infer::Network::from_cfg_file(files.cfg);
  net.load_weights(files.weights);
  const std::string output = o.output.empty() ? default_output(files) : o.output;
  infer::OnnxOptions options;
  options.decode = o.decode;
  options.producer_version = XYOLO_VERSION;
  const infer::OnnxGraph graph = infer::export_onnx(net, output, options);
  if (!files.manifest.empty()) record_in_manifest(files.manifest, output, graph, o.decode);
  if (!o.quiet) {
    const auto dims = [](const infer::OnnxTensor& t) {
      std::string text = t.name + " [";
      for (size_t k = 0; k < t.shape.size(); ++k)
        text += (k ? "," : "") + std::to_string(t.shape[k]);
      return text + "]";
    };
    std::cout << "wrote " << output << " (ONNX opset " << graph.opset << "): " << dims(graph.input)
              << " ->";
    for (const auto& t : graph.outputs) std::cout << " " << dims(t);
    std::cout << (files.manifest.empty() ? "" : "; recorded in " + files.manifest) << "\n";
  }
  return 0;
}

#else

static int run_export(const ExportOptions&) {
  throw std::runtime_error(
      "this xyolo was built without ONNX: install libonnx-dev and libprotobuf-dev "
      "(bash scripts/setup.sh) and build again");
}

#endif

void add_export(CLI::App& app, Run& run) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* c = app.add_subcommand(
      "export", "the model as ONNX (XNOR layers exact) for OpenCV DNN, OpenVINO, TensorRT");
  add_model_options(*c, o->model);
  c->add_option("--format", o->format, "output format")
      ->check(CLI::IsMember({"onnx"}))
      ->capture_default_str();
  c->add_option("-o,--output", o->output,
                "the ONNX file (default: model.onnx in the model folder, else the cfg's name)");
  c->add_flag("--decode", o->decode,
              "one output `detections` (1 x K x (4 + classes): x1 y1 x2 y2 in input pixels, then "
              "each class's confidence) instead of the raw [yolo] heads");
  c->add_flag("-q,--quiet", o->quiet, "print nothing on success");
  c->callback([o, &run] { run = [o] { return run_export(*o); }; });
}

}  // namespace xyolo::apps
