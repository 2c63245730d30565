#include "yaml_tree.h"

#include <yaml.h>

#include <algorithm>
#include <cctype>

#include <nlohmann/json.hpp>

#include "text_util.h"

#include <map>
#include <memory>

#include "xyolo/dataset/error.h"
#include "xyolo/dataset/schema.h"

namespace xyolo::dataset {

const YamlNode* YamlNode::find(const std::string& key) const {
  for (const Entry& entry : entries)
    if (entry.key == key) return &entry.value;
  return nullptr;
}

bool YamlNode::is_null() const {
  return kind == Kind::kScalar && !quoted &&
         (scalar.empty() || scalar == "~" || scalar == "null" || scalar == "Null" ||
          scalar == "NULL");
}

namespace {

class Parser {
 public:
  Parser(const std::string& text, const std::string& path) : path_(path) {
    yaml_parser_initialize(&parser_);
    yaml_parser_set_input_string(&parser_, reinterpret_cast<const unsigned char*>(text.data()),
                                 text.size());
  }
  ~Parser() {
    if (has_event_) yaml_event_delete(&event_);
    yaml_parser_delete(&parser_);
  }

  YamlNode document() {
    next();  // stream start
    next();
    if (event_.type == YAML_STREAM_END_EVENT) return YamlNode{};  // empty file
    next();                                                       // document start -> root
    return node();
  }

 private:
  void next() {
    if (has_event_) yaml_event_delete(&event_);
    has_event_ = false;
    if (!yaml_parser_parse(&parser_, &event_))
      throw InputError({path_, int(parser_.problem_mark.line) + 1},
                       std::string("YAML syntax: ") +
                           (parser_.problem ? parser_.problem : "unreadable") +
                           (parser_.context ? std::string(" ") + parser_.context : ""));
    has_event_ = true;
  }

  static std::string text(const yaml_char_t* chars) {
    return chars ? reinterpret_cast<const char*>(chars) : "";
  }

  // Builds the node that starts at the current event; leaves the event after it current.
  YamlNode node() {
    YamlNode result;
    result.line = int(event_.start_mark.line) + 1;
    const size_t first_node = nodes_++;
    // Each level is a call: a file of 100,000 '[' overflowed the stack (found by
    // fuzz_augment_config). Exports nest 6 levels deep.
    if (depth_ >= kMaxDepth)
      throw InputError({path_, result.line},
                       "YAML nested deeper than " + std::to_string(kMaxDepth) + " levels: refused");
    struct Level {
      int& depth;
      explicit Level(int& d) : depth(++d) {}
      ~Level() { --depth; }
    } level(depth_);
    std::string anchor;
    switch (event_.type) {
      case YAML_ALIAS_EVENT: {
        auto found = anchors_.find(text(event_.data.alias.anchor));
        if (found == anchors_.end())
          throw InputError({path_, result.line},
                           "YAML alias *" + text(event_.data.alias.anchor) + " has no anchor");
        // Aliases copy their anchor's tree: nested ones grow it exponentially (a "billion
        // laughs" file). Exports alias only small metadata maps, so the copies have a limit.
        nodes_ += found->second.nodes;
        aliased_nodes_ += found->second.nodes;
        if (aliased_nodes_ > kMaxAliasedNodes)
          throw InputError({path_, result.line}, "YAML aliases expand to more than " +
                                                     std::to_string(kMaxAliasedNodes) +
                                                     " nodes: refused");
        result = found->second.node;
        next();
        return result;
      }
      case YAML_SCALAR_EVENT:
        anchor = text(event_.data.scalar.anchor);
        result.scalar.assign(reinterpret_cast<const char*>(event_.data.scalar.value),
                             event_.data.scalar.length);
        result.quoted = event_.data.scalar.style == YAML_SINGLE_QUOTED_SCALAR_STYLE ||
                        event_.data.scalar.style == YAML_DOUBLE_QUOTED_SCALAR_STYLE;
        next();
        break;
      case YAML_SEQUENCE_START_EVENT:
        anchor = text(event_.data.sequence_start.anchor);
        result.kind = YamlNode::Kind::kSequence;
        next();
        while (event_.type != YAML_SEQUENCE_END_EVENT) result.items.push_back(node());
        next();
        break;
      case YAML_MAPPING_START_EVENT:
        anchor = text(event_.data.mapping_start.anchor);
        result.kind = YamlNode::Kind::kMap;
        next();
        // A repeated key would be one entry to the schema (the JSON object keeps one) and two
        // to the reader (found by fuzz_imagetagger_yaml: an annotation without a type).
        for (std::map<std::string, int> lines; event_.type != YAML_MAPPING_END_EVENT;) {
          const int key_line = int(event_.start_mark.line) + 1;
          YamlNode key = node();
          if (key.kind != YamlNode::Kind::kScalar)
            throw InputError({path_, key_line}, "YAML map keys must be scalars");
          const auto [first, fresh] = lines.emplace(key.scalar, key_line);
          if (!fresh)
            throw InputError({path_, key_line}, "key '" + key.scalar +
                                                    "' repeated (first on line " +
                                                    std::to_string(first->second) + ")");
          YamlNode value = node();
          result.entries.push_back({std::move(key.scalar), key_line, std::move(value)});
        }
        next();
        break;
      default:
        throw InputError({path_, result.line}, "unexpected YAML event");
    }
    if (!anchor.empty()) anchors_[anchor] = {result, nodes_ - first_node};
    return result;
  }

  struct Anchored {
    YamlNode node;
    size_t nodes = 0;  // in its tree, aliases expanded
  };
  static constexpr size_t kMaxAliasedNodes = 1'000'000;  // about 100 MB of copies
  static constexpr int kMaxDepth = 200;

  std::string path_;
  yaml_parser_t parser_;
  yaml_event_t event_;
  bool has_event_ = false;
  std::map<std::string, Anchored> anchors_;
  size_t nodes_ = 0, aliased_nodes_ = 0;
  int depth_ = 0;
};

}  // namespace

YamlNode parse_yaml(const std::string& text, const std::string& path) {
  return Parser(text, path).document();
}

// YAML 1.1 plain scalars as PyYAML types them; quoted scalars ('True') stay strings.
static nlohmann::json scalar_to_json(const YamlNode& node) {
  const std::string& text = node.scalar;
  if (!node.quoted) {
    if (node.is_null()) return nullptr;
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

nlohmann::json yaml_to_json(const YamlNode& node) {
  switch (node.kind) {
    case YamlNode::Kind::kMap: {
      nlohmann::json object = nlohmann::json::object();
      for (const auto& entry : node.entries) object[entry.key] = yaml_to_json(entry.value);
      return object;
    }
    case YamlNode::Kind::kSequence: {
      nlohmann::json array = nlohmann::json::array();
      for (const YamlNode& item : node.items) array.push_back(yaml_to_json(item));
      return array;
    }
    default:
      return scalar_to_json(node);
  }
}

// The YAML line of the value a schema path names (the deepest node that exists on the path).
int yaml_line_of_path(const YamlNode* node, const std::vector<std::string>& path) {
  int line = node->line;
  for (const std::string& key : path) {
    const YamlNode* next = nullptr;
    int index = 0;
    if (node->kind == YamlNode::Kind::kMap) {
      for (const auto& entry : node->entries)
        if (entry.key == key) next = &entry.value, line = entry.line;
    } else if (node->kind == YamlNode::Kind::kSequence && parse_int(key, index) && index >= 0 &&
               size_t(index) < node->items.size()) {
      next = &node->items[size_t(index)];
      line = next->line;
    }
    if (!next) break;
    node = next;
  }
  return line;
}

std::string yaml_path_text(const std::vector<std::string>& path) {
  std::string text;
  for (const std::string& part : path) text += (text.empty() ? "" : ".") + part;
  return text.empty() ? "the document" : text;
}

}  // namespace xyolo::dataset

namespace xyolo::dataset {

nlohmann::json parse_yaml_config(const std::string& text, const std::string& file,
                                 const std::string& schema_name, const std::string& what) {
  const YamlNode root = parse_yaml(text, file);
  if (root.kind != YamlNode::Kind::kMap && !root.is_null())
    throw InputError({file, root.line}, what);
  const nlohmann::json json =
      root.kind == YamlNode::Kind::kMap ? yaml_to_json(root) : nlohmann::json::object();
  const auto problems = validate_against_schema(json, schema_name);
  if (problems.empty()) return json;
  const auto deepest = std::max_element(problems.begin(), problems.end(), [](auto& a, auto& b) {
    return a.path.size() < b.path.size();
  });
  std::vector<std::string> path = deepest->path;
  std::string message = deepest->message;
  const std::string marker = "additionalProperties' constraints: '";
  const size_t at = message.find(marker);
  if (at != std::string::npos) {  // an unknown key: point at the key itself
    const std::string key =
        message.substr(at + marker.size(), message.size() - at - marker.size() - 2);
    path.push_back(key);
    message = "unknown key '" + key + "' (known keys: schemas/" + schema_name + ")";
  }
  throw InputError({file, yaml_line_of_path(&root, path)},
                   "at " + yaml_path_text(path) + ": " + message);
}

int yaml_line(const std::string& text, const std::string& file,
              const std::vector<std::string>& path) {
  const YamlNode root = parse_yaml(text, file);
  return yaml_line_of_path(&root, path);
}

}  // namespace xyolo::dataset
