// Darknet datasets as both Darknets lay them out: obj.data names the lists and obj.names, each list
// line an image, each image a label file of "class cx cy w h" lines (normalised to the image).
#include <algorithm>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "text_util.h"
#include "xyolo/dataset/image_file.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {
namespace {

struct DataFile {
  std::map<std::string, std::string> values;
  std::map<std::string, int> lines;
};

DataFile read_data_file(const std::string& path) {
  DataFile data;
  std::istringstream lines(read_text_file(path));
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++number;
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const size_t equals = line.find('=');
    if (equals == std::string::npos)
      throw InputError({path, number}, "expected KEY = VALUE, got '" + line + "'");
    const std::string key = trim(line.substr(0, equals));
    data.values[key] = trim(line.substr(equals + 1));
    data.lines[key] = number;
  }
  nlohmann::json object(data.values);
  for (const SchemaProblem& p : validate_against_schema(object, "darknet-obj-data.schema.json")) {
    const std::string key = p.path.empty() ? "" : p.path.front();
    throw InputError({path, data.lines.count(key) ? data.lines[key] : 0},
                     (key.empty() ? "" : key + ": ") + p.message);
  }
  return data;
}

// Darknet resolves these paths from where it runs; datasets are run from their own folder.
std::string resolve(const fs::path& base, const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute()) return p.string();
  const fs::path beside = base / p;
  return fs::exists(beside) || !fs::exists(p) ? beside.lexically_normal().string() : p.string();
}

// What a dataset names must lie inside its own folder: another team's obj.data or list cannot
// make us read files elsewhere. Symlinks inside the folder are the user's, and are followed.
std::string inside_dataset(const fs::path& base, const std::string& path,
                           const SourceLocation& where, const std::string& what) {
  if (!path_inside(base.string(), path))
    throw InputError(where, what + " " + fs::absolute(path).lexically_normal().string() +
                                " lies outside the dataset's folder " +
                                fs::absolute(base).lexically_normal().string() +
                                ": a Darknet dataset may name only files inside its folder");
  return path;
}

std::vector<std::string> read_lines(const std::string& path) {
  std::vector<std::string> result;
  std::istringstream lines(read_text_file(path));
  for (std::string line; std::getline(lines, line);)
    if (!trim(line).empty()) result.push_back(trim(line));
  return result;
}

std::string find_label_file(const fs::path& base, const std::string& image_path) {
  for (const std::string& candidate :
       {alexeyab_label_path(image_path), pjreddie_label_path(image_path)})
    if (candidate != image_path && path_inside(base.string(), candidate) && fs::exists(candidate))
      return candidate;
  throw InputError({image_path, 0}, "no label file: looked for " + alexeyab_label_path(image_path) +
                                        " and " + pjreddie_label_path(image_path));
}

std::vector<Annotation> read_label_file(const std::string& path, int width, int height,
                                        const std::vector<std::string>& types) {
  std::vector<Annotation> annotations;
  std::istringstream lines(read_text_file(path));
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++number;
    if (trim(line).empty()) continue;
    std::istringstream fields(line);
    std::vector<std::string> values;
    for (std::string v; fields >> v;) values.push_back(v);
    int cls = 0;
    double cx, cy, w, h;
    if (values.size() != 5 || !parse_int(values[0], cls) || !parse_double(values[1], cx) ||
        !parse_double(values[2], cy) || !parse_double(values[3], w) || !parse_double(values[4], h))
      throw InputError({path, number}, "expected 'CLASS CX CY W H', got '" + trim(line) + "'");
    if (cls < 0 || size_t(cls) >= types.size())
      throw InputError({path, number}, "class " + values[0] + " outside 0.." +
                                           std::to_string(types.size() - 1) + " of obj.names");
    Annotation a;
    a.type = types[cls];
    a.where = {path, number};
    a.vector = {{(cx - w / 2) * width, (cy - h / 2) * height},
                {(cx + w / 2) * width, (cy + h / 2) * height}};
    annotations.push_back(std::move(a));
  }
  return annotations;
}

}  // namespace

std::string pjreddie_label_path(const std::string& image_path) {
  std::string path = image_path;
  const std::pair<const char*, const char*> rules[] = {
      {"images", "labels"}, {"JPEGImages", "labels"}, {"raw", "labels"}, {".jpg", ".txt"},
      {".png", ".txt"},     {".JPG", ".txt"},         {".JPEG", ".txt"}};
  for (const auto& [find, replace] : rules) {
    const size_t at = path.find(find);
    if (at != std::string::npos) path.replace(at, strlen(find), replace);
  }
  return path;
}

std::string alexeyab_label_path(const std::string& image_path) {
  return fs::path(image_path).replace_extension(".txt").string();
}

namespace {

// The images of a dataset folder that has no obj.data: every JPEG/PNG in DIR/images, else in DIR.
std::vector<std::string> images_in_folder(const fs::path& dir) {
  const fs::path folder = fs::is_directory(dir / "images") ? dir / "images" : dir;
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string ext = to_lower(entry.path().extension().string());
    if (entry.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png"))
      names.push_back(fs::relative(entry.path(), dir).generic_string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

ImageEntry read_darknet_image(const fs::path& base, const std::string& line,
                              const SourceLocation& where, const std::vector<std::string>& types) {
  ImageEntry image;
  const std::string image_path = inside_dataset(base, resolve(base, line), where, "image");
  // Named from the dataset's folder, whichever way the list named it (absolute, or from where
  // Darknet runs).
  image.name = fs::absolute(image_path)
                   .lexically_normal()
                   .lexically_relative(fs::absolute(base).lexically_normal())
                   .generic_string();
  image.images_dir = base.string();
  image.where = where;
  if (!fs::is_regular_file(image_path))
    throw InputError(where, "image " + image_path +
                                (fs::exists(image_path) ? " is not a file" : " does not exist"));
  const ImageHeader header = inspect_image_bytes(read_file_bytes(image_path));
  if (header.width <= 0 || header.height <= 0)
    throw InputError(where, "image " + image_path + " is not a readable JPEG or PNG");
  image.width = header.width;
  image.height = header.height;
  image.annotations =
      read_label_file(find_label_file(base, image_path), image.width, image.height, types);
  return image;
}

}  // namespace

Export read_darknet(const std::string& path, const ReadOptions& options) {
  const bool bare_folder = fs::is_directory(path) && !fs::exists(fs::path(path) / "obj.data");
  const std::string data_path =
      fs::is_directory(path) ? (fs::path(path) / "obj.data").string() : path;
  const fs::path base = fs::path(data_path).parent_path();
  DataFile data;
  if (bare_folder) {  // images with labels beside them and obj.names: AlexeyAB's plain layout
    if (!fs::exists(base / "obj.names"))
      throw InputError({path, 0},
                       "a Darknet dataset needs obj.data, or obj.names beside its images");
    data.values = {{"names", "obj.names"}};
  } else {
    data = read_data_file(data_path);
  }
  Export result;
  result.path = bare_folder ? (base / "obj.names").string() : data_path;
  result.format = ExportFormat::kDarknet;
  result.boxes_are_labels = true;
  result.sha256 = sha256_file(result.path);

  const std::string names_path =
      inside_dataset(base, resolve(base, data.values.at("names")),
                     {data_path, data.lines.count("names") ? data.lines.at("names") : 0}, "names");
  std::vector<std::string> types = read_lines(names_path);
  int classes = int(types.size());
  if (!bare_folder && !parse_int(data.values.at("classes"), classes))
    throw InputError({data_path, data.lines.at("classes")},
                     "classes: not an integer of int's range");
  if (int(types.size()) != classes)
    throw InputError({data_path, data.lines.at("classes")},
                     "classes = " + std::to_string(classes) + " but " + names_path + " has " +
                         std::to_string(types.size()) + " names");
  for (const auto& [id, type] : options.darknet_types) {
    if (id < 0 || id >= classes)
      throw InputError({result.path, 0}, "--classes names id " + std::to_string(id) +
                                             ", outside 0.." + std::to_string(classes - 1));
    types[id] = type;
  }
  if (bare_folder) {
    for (const std::string& name : images_in_folder(base))
      result.images.push_back(read_darknet_image(base, name, {(base / name).string(), 0}, types));
    return result;
  }
  for (const std::string& list_key : options.darknet_lists) {
    auto it = data.values.find(list_key);
    if (it == data.values.end() && list_key == "valid")
      it = data.values.find("test");  // the older name
    if (it == data.values.end()) continue;
    const std::string list_path =
        inside_dataset(base, resolve(base, it->second), {data_path, data.lines.at(it->first)},
                       "list " + it->first);
    int number = 0;
    std::istringstream lines(read_text_file(list_path));
    for (std::string line; std::getline(lines, line);) {
      ++number;
      if (!trim(line).empty())
        result.images.push_back(read_darknet_image(base, trim(line), {list_path, number}, types));
    }
  }
  return result;
}

}  // namespace xyolo::dataset
