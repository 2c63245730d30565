#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <openssl/evp.h>

#include "text_util.h"
#include "xyolo/dataset/readers.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {

std::string image_path(const ImageEntry& entry) {
  return entry.images_dir.empty() ? entry.name : (fs::path(entry.images_dir) / entry.name).string();
}

const char* format_name(ExportFormat format) {
  switch (format) {
    case ExportFormat::kImageTaggerLines:
      return "lines";
    case ExportFormat::kImageTaggerYaml:
      return "yaml";
    case ExportFormat::kDarknet:
      return "darknet";
  }
  return "?";
}

ExportFormat parse_format_name(const std::string& name) {
  for (ExportFormat f :
       {ExportFormat::kImageTaggerLines, ExportFormat::kImageTaggerYaml, ExportFormat::kDarknet})
    if (name == format_name(f)) return f;
  throw std::invalid_argument("unknown format '" + name + "' (expected lines, yaml or darknet)");
}

ExportFormat detect_format(const std::string& path) {
  if (fs::is_directory(path)) {
    if (fs::exists(fs::path(path) / "obj.data") || fs::exists(fs::path(path) / "obj.names"))
      return ExportFormat::kDarknet;
    throw InputError(
        {path, 0},
        "a folder without obj.data or obj.names: give an export file or a Darknet dataset");
  }
  std::ifstream in(path);
  if (!in) throw InputError({path, 0}, "cannot open file");
  // The first meaningful line decides: `a|b|c` is the line format, `key = value` with a Darknet key
  // is obj.data, `key:` is YAML.
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const std::string text = trim(line);
    if (text.empty() || text[0] == '#') continue;
    if (split(text, '|').size() >= 3) return ExportFormat::kImageTaggerLines;
    const size_t equals = text.find('=');
    if (equals != std::string::npos) {
      const std::string key = trim(text.substr(0, equals));
      if (key == "classes" || key == "train" || key == "valid" || key == "names")
        return ExportFormat::kDarknet;
    }
    if (text.find(':') != std::string::npos) return ExportFormat::kImageTaggerYaml;
    throw InputError({path, number},
                     "cannot tell the export's format from this line; use --format");
  }
  throw InputError({path, 0}, "empty export file");
}

Export read_export(const std::string& path, const ReadOptions& options) {
  const ExportFormat format = options.format ? *options.format : detect_format(path);
  Export result;
  switch (format) {
    case ExportFormat::kImageTaggerLines:
      result = read_imagetagger_lines(path);
      break;
    case ExportFormat::kImageTaggerYaml:
      result = read_imagetagger_yaml(path);
      break;
    case ExportFormat::kDarknet:
      return read_darknet(path, options);
  }
  for (ImageEntry& image : result.images) image.images_dir = options.images_dir;
  return result;
}

bool path_inside(const std::string& folder, const std::string& path) {
  fs::path root = fs::absolute(folder.empty() ? "." : folder).lexically_normal();
  if (!root.has_filename() && root.has_parent_path() && root != root.root_path())
    root = root.parent_path();  // "/a/b/" as "/a/b"
  const fs::path relative =
      fs::absolute(path.empty() ? "." : path).lexically_normal().lexically_relative(root);
  return !relative.empty() && *relative.begin() != "..";
}

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path, 0}, "cannot open file");
  EVP_MD_CTX* context = EVP_MD_CTX_new();
  EVP_DigestInit_ex(context, EVP_sha256(), nullptr);
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    EVP_DigestUpdate(context, buffer.data(), size_t(in.gcount()));
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(context, digest, &length);
  EVP_MD_CTX_free(context);
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

}  // namespace xyolo::dataset
