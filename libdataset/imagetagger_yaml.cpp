// ImageTagger YAML exports. The YAML is turned into JSON and checked against
// schemas/imagetagger-yaml.schema.json; a schema problem is reported at the YAML line it comes
// from.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "text_util.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"
#include "yaml_tree.h"

namespace xyolo::dataset {
namespace {

// The schema has checked the types, so a present, non-null flag is a boolean.
bool flag(const YamlNode& annotation, const char* key, bool fallback) {
  const YamlNode* value = annotation.find(key);
  return value && !value->is_null() ? yaml_to_json(*value).get<bool>() : fallback;
}

Annotation read_annotation(const YamlNode& node, const std::string& path) {
  Annotation annotation;
  annotation.where = {path, node.line};
  annotation.type = node.find("type")->scalar;
  const YamlNode* vector = node.find("vector");
  const bool listed = vector && vector->kind == YamlNode::Kind::kSequence;
  const bool not_in_image_marker =
      listed && vector->items.size() == 1 &&
      vector->items[0].kind == YamlNode::Kind::kScalar;  // [notinimage]
  if (listed && !not_in_image_marker)
    for (const YamlNode& point : vector->items) {
      Point p;  // the schema has checked the shape; a number can still be past double's range
      if (!parse_double(point.items[0].scalar, p.x) || !parse_double(point.items[1].scalar, p.y))
        throw InputError({path, point.line}, "a point that is not two numbers");
      annotation.vector.push_back(p);
    }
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
  for (const char* suffix : {".yaml", ".yml", ".export"}) {
    const size_t n = std::strlen(suffix);
    if (stem.size() > n && stem.compare(stem.size() - n, n, suffix) == 0)
      stem.erase(stem.size() - n);
  }
  return stem;
}

}  // namespace

Export read_imagetagger_yaml(const std::string& path) {
  Export result;
  result.path = path;
  result.format = ExportFormat::kImageTaggerYaml;
  result.sha256 = sha256_file(path);
  const YamlNode root = parse_yaml(read_text_file(path), path);
  const auto problems = validate_against_schema(yaml_to_json(root), "imagetagger-yaml.schema.json");
  if (!problems.empty()) {
    // The deepest problem is the most specific: oneOf reports each branch's failure above it.
    const auto deepest = std::max_element(problems.begin(), problems.end(), [](auto& a, auto& b) {
      return a.path.size() < b.path.size();
    });
    throw InputError({path, yaml_line_of_path(&root, deepest->path)},
                     "not an ImageTagger YAML export: at " + yaml_path_text(deepest->path) + ": " +
                         deepest->message);
  }
  const YamlNode* labels = root.find("labels");
  const YamlNode* images = labels ? labels : root.find("images");
  std::string imageset = labels ? export_stem(path) : "";
  if (const YamlNode* set = root.find("set")) imageset = set->scalar;
  for (const auto& item : images->entries) {
    ImageEntry image;
    image.name = item.key;
    image.where = {path, item.line};
    if (!parse_int(item.value.find("width")->scalar, image.width) ||
        !parse_int(item.value.find("height")->scalar, image.height))
      throw InputError(image.where, "width and height must be integers of int's range");
    image.imageset = imageset.empty() ? torso_imageset(image.name) : imageset;
    if (const YamlNode* annotations = item.value.find("annotations"))
      for (const YamlNode& annotation : annotations->items)
        image.annotations.push_back(read_annotation(annotation, path));
    result.images.push_back(std::move(image));
  }
  return result;
}

}  // namespace xyolo::dataset
