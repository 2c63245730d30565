// ImageTagger YAML exports. The YAML is turned into JSON and checked against
// schemas/imagetagger-yaml.schema.json; a schema problem is reported at the YAML line it comes from.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "text_util.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"

namespace xyolo::dataset {
namespace {

int line_of(const YAML::Node& node) { return node.Mark().line + 1; }

// YAML 1.1 plain scalars as PyYAML types them; quoted scalars ('True') stay strings.
nlohmann::json scalar_to_json(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() != "!") {
    if (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL")
      return nullptr;
    if (text == "true" || text == "True" || text == "TRUE") return true;
    if (text == "false" || text == "False" || text == "FALSE") return false;
    int integer = 0;
    if (parse_int(text, integer)) return integer;
    double number = 0;
    if (parse_double(text, number) && !std::isalpha(static_cast<unsigned char>(text.back())))
      return number;
  }
  return text;
}

nlohmann::json to_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json object = nlohmann::json::object();
      for (const auto& item : node) object[item.first.Scalar()] = to_json(item.second);
      return object;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json array = nlohmann::json::array();
      for (const auto& item : node) array.push_back(to_json(item));
      return array;
    }
    case YAML::NodeType::Scalar: return scalar_to_json(node);
    default: return nullptr;
  }
}

// The YAML line of the value a schema path names (the deepest node that exists on the path).
int line_of_path(YAML::Node node, const std::vector<std::string>& path) {
  int line = line_of(node);
  for (const std::string& key : path) {
    YAML::Node next;
    if (node.IsMap()) {
      next = node[key];
    } else if (node.IsSequence()) {
      int index = 0;
      if (!parse_int(key, index) || index < 0 || size_t(index) >= node.size()) break;
      next = node[size_t(index)];
    }
    if (!next.IsDefined()) break;
    node = next;
    if (node.Mark().line >= 0) line = line_of(node);
  }
  return line;
}

std::string joined(const std::vector<std::string>& path) {
  std::string text;
  for (const std::string& part : path) text += (text.empty() ? "" : ".") + part;
  return text.empty() ? "the document" : text;
}

bool flag(const YAML::Node& annotation, const char* key, bool fallback) {
  const YAML::Node value = annotation[key];
  return value.IsDefined() && !value.IsNull() ? to_json(value).get<bool>() : fallback;
}

Annotation read_annotation(const YAML::Node& node, const std::string& path) {
  Annotation annotation;
  annotation.where = {path, line_of(node)};
  annotation.type = node["type"].Scalar();
  const YAML::Node vector = node["vector"];
  const bool listed = vector.IsDefined() && vector.IsSequence();
  const bool not_in_image_marker = listed && vector.size() == 1 && vector[0].IsScalar();  // [notinimage]
  if (listed && !not_in_image_marker)
    for (const auto& point : vector)
      annotation.vector.push_back({point[0].as<double>(), point[1].as<double>()});
  const bool has_vector = !annotation.vector.empty();
  annotation.in_image = flag(node, "in_image", flag(node, "inimage", has_vector));
  if (!annotation.in_image) annotation.vector.clear();
  annotation.blurred = flag(node, "blurred", false);
  annotation.concealed = flag(node, "concealed", false);
  return annotation;
}

// TORSO-21 names images "<imagesetId>-<originalName>".
std::string torso_imageset(const std::string& name) {
  const size_t dash = name.find('-');
  if (dash == 0 || dash == std::string::npos) return "";
  for (size_t i = 0; i < dash; ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return "";
  return name.substr(0, dash);
}

std::string export_stem(const std::string& path) {
  std::string stem = std::filesystem::path(path).filename().string();
  for (const char* suffix : {".yaml", ".yml", ".export"})
    if (stem.size() > strlen(suffix) && stem.compare(stem.size() - strlen(suffix), std::string::npos, suffix) == 0)
      stem.erase(stem.size() - strlen(suffix));
  return stem;
}

}  // namespace

Export read_imagetagger_yaml(const std::string& path) {
  Export result;
  result.path = path;
  result.format = ExportFormat::kImageTaggerYaml;
  result.sha256 = sha256_file(path);
  YAML::Node root;
  try {
    root = YAML::Load(read_text_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError({path, e.mark.line + 1}, "YAML syntax: " + e.msg);
  }
  const auto problems = validate_against_schema(to_json(root), "imagetagger-yaml.schema.json");
  if (!problems.empty()) {
    // The deepest problem is the most specific: oneOf reports each branch's failure above it.
    const auto deepest = std::max_element(problems.begin(), problems.end(), [](auto& a, auto& b) {
      return a.path.size() < b.path.size();
    });
    throw InputError({path, line_of_path(root, deepest->path)},
                     "not an ImageTagger YAML export: at " + joined(deepest->path) + ": " +
                         deepest->message);
  }
  const bool per_imageset = bool(root["labels"]);
  const YAML::Node images = per_imageset ? root["labels"] : root["images"];
  std::string imageset;
  if (per_imageset) imageset = export_stem(path);
  if (root["set"]) imageset = root["set"].Scalar();
  for (const auto& item : images) {
    ImageEntry image;
    image.name = item.first.Scalar();
    image.where = {path, line_of(item.first)};
    image.width = item.second["width"].as<int>();
    image.height = item.second["height"].as<int>();
    image.imageset = imageset.empty() ? torso_imageset(image.name) : imageset;
    for (const auto& annotation : item.second["annotations"])
      image.annotations.push_back(read_annotation(annotation, path));
    result.images.push_back(std::move(image));
  }
  return result;
}

}  // namespace xyolo::dataset
