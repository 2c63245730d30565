#include "xyolo/dataset/schema.h"

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

namespace xyolo::schemas {
const std::vector<std::pair<std::string_view, std::string_view>>& embedded();
}

namespace xyolo::dataset {
namespace {

// valijson reports paths as "<root>", "[key]", "[0]"; we keep the bare keys.
std::vector<std::string> bare_path(const std::vector<std::string>& context) {
  std::vector<std::string> path;
  for (const std::string& part : context) {
    if (part == "<root>") continue;
    if (part.size() >= 2 && part.front() == '[' && part.back() == ']') {
      std::string key = part.substr(1, part.size() - 2);
      if (key.size() >= 2 && key.front() == '"' && key.back() == '"')
        key = key.substr(1, key.size() - 2);
      path.push_back(key);
    } else {
      path.push_back(part);
    }
  }
  return path;
}

// Parsed schemas are cached: parsing costs more than validating a small document.
const valijson::Schema& parsed_schema(std::string_view name) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<valijson::Schema>, std::less<>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto found = cache.find(name);
  if (found != cache.end()) return *found->second;
  nlohmann::json document = nlohmann::json::parse(schema_text(name));
  auto schema = std::make_unique<valijson::Schema>();
  valijson::SchemaParser parser;
  valijson::adapters::NlohmannJsonAdapter adapter(document);
  parser.populateSchema(adapter, *schema);
  return *cache.emplace(std::string(name), std::move(schema)).first->second;
}

// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past
// U+10FFFF).
bool is_utf8(const std::string& text) {
  static const uint32_t kSmallest[5] = {0, 0, 0x80, 0x800, 0x10000};
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p < end) {
    const unsigned char c = *p;
    const int length = c < 0x80           ? 1
                       : (c >> 5) == 0x6  ? 2
                       : (c >> 4) == 0xE  ? 3
                       : (c >> 3) == 0x1E ? 4
                                          : 0;
    if (length == 0 || end - p < length) return false;
    uint32_t code = length == 1 ? c : c & (0x7F >> length);
    for (int k = 1; k < length; ++k) {
      if ((p[k] & 0xC0) != 0x80) return false;
      code = (code << 6) | (p[k] & 0x3F);
    }
    if (code < kSmallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
      return false;
    p += length;
  }
  return true;
}

// The path to the first string (key or value) that is not UTF-8, or nullopt. valijson (Debian's
// 1.0) indexes a table with the bytes of a string whose length it measures, and reads past it on
// bytes that are not UTF-8 (found by fuzz_darknet_dataset): such documents never reach it.
std::optional<std::vector<std::string>> first_non_utf8(const nlohmann::json& value) {
  if (value.is_string()) {
    if (!is_utf8(value.get_ref<const std::string&>())) return std::vector<std::string>{};
  } else if (value.is_object()) {
    for (const auto& [key, item] : value.items()) {
      if (!is_utf8(key)) return std::vector<std::string>{};
      if (auto path = first_non_utf8(item)) {
        path->insert(path->begin(), key);
        return path;
      }
    }
  } else if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i)
      if (auto path = first_non_utf8(value[i])) {
        path->insert(path->begin(), std::to_string(i));
        return path;
      }
  }
  return std::nullopt;
}

}  // namespace

std::string_view schema_text(std::string_view schema_name) {
  for (const auto& [name, text] : schemas::embedded())
    if (name == schema_name) return text;
  throw std::invalid_argument("no schema named " + std::string(schema_name) + " in schemas/");
}

std::vector<SchemaProblem> validate_against_schema(const nlohmann::json& document,
                                                   std::string_view schema_name) {
  if (auto path = first_non_utf8(document)) return {{*path, "text that is not UTF-8"}};
  const valijson::Schema& schema = parsed_schema(schema_name);
  // One validator per thread: it caches the std::regex of every pattern it has met, and building
  // them dominated reading the line format (480 ms for robocup_ml's 5,106 lines without the cache).
  thread_local valijson::Validator validator;
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter target(document);
  std::vector<SchemaProblem> problems;
  if (validator.validate(schema, target, &results)) return problems;
  valijson::ValidationResults::Error error;
  while (results.popError(error)) problems.push_back({bare_path(error.context), error.description});
  // Some constraints (propertyNames) fail without saying why.
  if (problems.empty())
    problems.push_back(
        {{}, "does not match " + std::string(schema_name) + " (a key or value it does not allow)"});
  return problems;
}

}  // namespace xyolo::dataset
