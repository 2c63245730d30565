// ImageTagger's line format, as its label_upload view parses it (images/views.py): fields split on
// '|', the vector `.replace(',}', '}')` then json.loads; we also accept single quotes, as its help
// text shows them.
#include <algorithm>
#include <map>
#include <sstream>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "text_util.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"

namespace xyolo::dataset {
namespace {

// ImageTagger's own normalisation, plus whitespace before the closing brace.
std::string normalise_vector_text(std::string text) {
  std::replace(text.begin(), text.end(), '\'', '"');
  const size_t close = text.find_last_not_of(" \t");
  if (close != std::string::npos && text[close] == '}') {
    size_t before = text.find_last_not_of(" \t", close - 1);
    if (before != std::string::npos && text[before] == ',') text.erase(before, 1);
  }
  return text;
}

std::vector<Point> parse_vector(const std::string& text, const SourceLocation& where) {
  nlohmann::json object;
  try {
    object = nlohmann::json::parse(normalise_vector_text(text));
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw InputError(
        where, "vector is not a JSON object like {\"x1\": 1, \"y1\": 2}: " + std::string(e.what()));
  }
  const auto problems = validate_against_schema(object, "imagetagger-vector.schema.json");
  if (!problems.empty()) {
    const SchemaProblem& p = problems.back();
    throw InputError(where, "vector " + (p.path.empty() ? "" : "key " + p.path.back() + ": ") +
                                p.message + " (expected keys x1, y1, x2, y2, ... with numbers)");
  }
  std::map<int, Point> points;
  std::map<int, int> seen;  // index -> bit 1 for x, 2 for y
  for (const auto& [key, value] : object.items()) {
    int index = 0;  // the schema's pattern allows digits past int's range ("x99999999999")
    if (!parse_int(key.substr(1), index) || index < 1)
      throw InputError(where, "vector key " + key + ": not a point number");
    if (key[0] == 'x')
      points[index].x = value.get<double>();
    else
      points[index].y = value.get<double>();
    seen[index] |= key[0] == 'x' ? 1 : 2;
  }
  std::vector<Point> vector;
  int expected = 1;
  for (const auto& [index, bits] : seen) {
    if (index != expected)
      throw InputError(where, "vector skips point " + std::to_string(expected) + " (has x" +
                                  std::to_string(index) + ")");
    if (bits != 3)
      throw InputError(where, "vector has " + std::string(bits == 1 ? "x" : "y") +
                                  std::to_string(index) + " without " + (bits == 1 ? "y" : "x") +
                                  std::to_string(index));
    vector.push_back(points[index]);
    ++expected;
  }
  return vector;
}

void parse_flags(const std::string& flags, Annotation& annotation, const SourceLocation& where) {
  for (char c : flags) {
    if (c == 'b')
      annotation.blurred = true;
    else if (c == 'c')
      annotation.concealed = true;
    else if (c != ' ' && c != '\t')
      throw InputError(
          where, std::string("unknown flag '") + c + "' (expected b = blurred, c = concealed)");
  }
}

}  // namespace

Export read_imagetagger_lines(const std::string& path) {
  Export result;
  result.path = path;
  result.format = ExportFormat::kImageTaggerLines;
  result.sha256 = sha256_file(path);
  const std::string text = read_text_file(path);
  std::unordered_map<std::string, size_t> image_index;
  int line_number = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    const SourceLocation where{path, line_number};
    const std::vector<std::string> fields = split(line, '|');
    if (fields.size() < 3 || fields.size() > 4)
      throw InputError(where, "expected IMAGE|TYPE|VECTOR|FLAGS or IMAGE|TYPE|not in image, got " +
                                  std::to_string(fields.size()) + " field(s)");
    const std::string name = trim(fields[0]);
    Annotation annotation;
    annotation.type = trim(fields[1]);
    annotation.where = where;
    if (name.empty()) throw InputError(where, "empty image name");
    if (annotation.type.empty()) throw InputError(where, "empty annotation type");
    const std::string vector = trim(fields[2]);
    if (vector == "not in image" || vector == "{}") {
      annotation.in_image = false;
    } else {
      annotation.vector = parse_vector(vector, where);
      if (annotation.vector.empty()) annotation.in_image = false;
    }
    if (fields.size() == 4) parse_flags(fields[3], annotation, where);
    auto [it, inserted] = image_index.emplace(name, result.images.size());
    if (inserted) {
      ImageEntry image;
      image.name = name;
      image.where = where;
      result.images.push_back(std::move(image));
    }
    result.images[it->second].annotations.push_back(std::move(annotation));
  }
  return result;
}

}  // namespace xyolo::dataset
