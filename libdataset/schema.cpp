#include "xyolo/dataset/schema.h"

#include <map>
#include <memory>
#include <mutex>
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

}  // namespace

std::string_view schema_text(std::string_view schema_name) {
  for (const auto& [name, text] : schemas::embedded())
    if (name == schema_name) return text;
  throw std::invalid_argument("no schema named " + std::string(schema_name) + " in schemas/");
}

std::vector<SchemaProblem> validate_against_schema(const nlohmann::json& document,
                                                   std::string_view schema_name) {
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
