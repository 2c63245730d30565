// JSON Schema validation of the files xyolo reads and writes, against the schemas of schemas/
// (compiled into the library), with valijson.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace xyolo::dataset {

// One way a document breaks its schema. `path` lists the keys and array indices from the root down
// to the offending value, e.g. {"images", "1028-img00155.png", "annotations", "0", "vector"}.
struct SchemaProblem {
  std::vector<std::string> path;
  std::string message;
};

// Validates `document` against the schema file `schema_name` (e.g. "imagetagger-yaml.schema.json").
// Returns every problem found; empty when the document is valid. Throws std::invalid_argument for
// an unknown schema name.
std::vector<SchemaProblem> validate_against_schema(const nlohmann::json& document,
                                                   std::string_view schema_name);

// The text of an embedded schema (for tests and for `xyolo` to print). Throws for an unknown name.
std::string_view schema_text(std::string_view schema_name);

// A YAML config file (a map of sections) as JSON, validated against `schema_name` (libyaml). The
// first problem throws InputError at its line; an unknown key is named, with the schema to read.
// `what` names the file's kind for the error when the document is not a map.
nlohmann::json parse_yaml_config(const std::string& text, const std::string& file,
                                 const std::string& schema_name, const std::string& what);

// The line of the value that `path` (keys, and indices as text) names in a YAML text: the deepest
// node on the path that exists; 0 for none. For errors found after the schema's checks.
int yaml_line(const std::string& text, const std::string& file,
              const std::vector<std::string>& path);

}  // namespace xyolo::dataset
