// Writes a Darknet dataset that both Darknets read, built in a temporary sibling folder and
// renamed.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "parallel.h"
#include "text_util.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/progress.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp-" + std::to_string(getpid());
  {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      const int error = errno;  // ENOSPC on a full disk
      std::error_code ignored;
      fs::remove(temporary, ignored);
      throw std::runtime_error("cannot write " + path + ": " + std::strerror(error));
    }
  }
  fs::rename(temporary, path);
}

namespace {
const char* const kTemporaryTags[] = {"partial", "old", "augment"};
}  // namespace

std::string temporary_sibling(const std::string& out, const std::string& tag) {
  const fs::path target(out);
  return (target.parent_path() /
          ("." + target.filename().string() + "." + tag + "-" + std::to_string(getpid())))
      .string();
}

void remove_leftovers_of_killed_runs(const std::string& out) {
  const fs::path target = fs::absolute(out).lexically_normal();
  const fs::path parent = target.parent_path();
  const std::string prefix = "." + target.filename().string() + ".";
  std::error_code error;
  if (target.filename().empty() || !fs::is_directory(parent, error)) return;
  for (const auto& entry : fs::directory_iterator(parent, error)) {
    const std::string name = entry.path().filename().string();
    const size_t dash = name.rfind('-');
    if (name.rfind(prefix, 0) != 0 || dash == std::string::npos || dash < prefix.size()) continue;
    const std::string tag = name.substr(prefix.size(), dash - prefix.size());
    if (std::find(std::begin(kTemporaryTags), std::end(kTemporaryTags), tag) ==
        std::end(kTemporaryTags))
      continue;
    int pid = 0;
    if (!parse_int(name.substr(dash + 1), pid) || pid <= 0) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // its process is still there
    fs::remove_all(entry.path(), error);
  }
}

namespace {

// Removes the temporary folder unless the dataset was moved into place.
struct TemporaryFolder {
  fs::path path;
  bool keep = false;
  ~TemporaryFolder() {
    std::error_code ignored;
    if (!keep) fs::remove_all(path, ignored);
  }
};

// "sub/x.jpeg" (a JPEG) -> "images/sub/x.jpg": the extension both Darknets turn into ".txt".
std::string output_image_path(const PreparedImage& image) {
  fs::path path = fs::path("images") / image.name;
  if (image.kind != ImageKind::kUnknown) path.replace_extension(canonical_extension(image.kind));
  return path.generic_string();
}

void place_image(const PreparedImage& image, const fs::path& target, const WriteOptions& write) {
  const bool resize = write.resize.has_value();
  // Decoding proves the image readable; with a resize to at most half the size, libjpeg's DCT
  // scaling decodes at half resolution directly (about 3x faster on 608x800 sources).
  int flags = cv::IMREAD_COLOR;
  if (resize && write.resize->first * 2 <= image.width && write.resize->second * 2 <= image.height)
    flags = cv::IMREAD_REDUCED_COLOR_2;
  cv::Mat pixels = cv::imread(image.source, flags);
  if (pixels.empty()) throw std::runtime_error("image cannot be decoded");
  if (resize) {
    cv::Mat resized;
    cv::resize(pixels, resized, cv::Size(write.resize->first, write.resize->second), 0, 0,
               cv::INTER_AREA);
    const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, write.jpeg_quality};
    if (!cv::imwrite(target.string(), resized,
                     image.kind == ImageKind::kJpeg ? params : std::vector<int>{}))
      throw std::runtime_error("cannot write " + target.string() + ": " + std::strerror(errno));
    return;
  }
  std::error_code failed;
  if (write.image_mode == ImageMode::kHardlink) fs::create_hard_link(image.source, target, failed);
  if (write.image_mode == ImageMode::kSymlink)
    fs::create_symlink(fs::absolute(image.source), target, failed);
  if (write.image_mode == ImageMode::kCopy || failed) fs::copy_file(image.source, target);
}

std::string label_text(const std::vector<LabelBox>& boxes) {
  std::string text;
  for (const LabelBox& box : boxes) text += format_label_line(box) + "\n";
  return text;
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.flush())
    throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
}

nlohmann::json side_json(const PreparedDataset& data, const std::vector<int>& indices) {
  std::vector<int> boxes(data.class_names.size(), 0);
  int negatives = 0;
  for (int i : indices) {
    for (const LabelBox& b : data.images[i].boxes) ++boxes[b.cls];
    if (data.images[i].boxes.empty()) ++negatives;
  }
  return {{"images", indices.size()}, {"negatives", negatives}, {"boxes", boxes}};
}

nlohmann::json dataset_json(const PreparedDataset& data, const Split& split,
                            const DatasetOptions& options, const WriteOptions& write,
                            const Report& report) {
  const FootRule& foot = options.labels.foot;
  nlohmann::json class_map = nlohmann::json::object();
  for (const auto& [type, cls] : options.labels.classes.classes)
    class_map[type] = data.class_names[cls];
  nlohmann::json groups = nlohmann::json::array();
  for (const SplitGroup& g : split.groups)
    groups.push_back({{"name", g.name}, {"images", g.images}, {"side", g.test ? "test" : "train"}});
  nlohmann::json sources = nlohmann::json::array();
  for (const Export& e : data.exports)
    sources.push_back({{"path", fs::absolute(e.path).lexically_normal().string()},
                       {"format", format_name(e.format)},
                       {"sha256", e.sha256},
                       {"images_dir", e.images.empty() ? "" : e.images[0].images_dir}});
  nlohmann::json resize = nullptr;
  if (write.resize) resize = {write.resize->first, write.resize->second};
  return {{"version", 1},
          {"created_by", "xyolo convert"},
          {"classes", data.class_names},
          {"train", side_json(data, split.train)},
          {"test", side_json(data, split.test)},
          {"conversion",
           {{"goalpost_rule",
             {{"rule", "foot"},
              {"side_scale", foot.side_scale},
              {"min_side_px", foot.min_side_px},
              {"cap_at_post_height", foot.cap_at_post_height},
              {"hidden_foot_px", foot.hidden_foot_px}}},
            {"drop_blurred", options.labels.drop_blurred},
            {"drop_concealed", options.labels.drop_concealed},
            {"resize", resize},
            {"class_map", class_map}}},
          {"split",
           {{"test_fraction", options.split.test_fraction},
            {"seed", options.split.seed},
            {"group_by", options.split.group_by},
            {"groups", groups}}},
          {"sources", sources},
          {"counts", report.to_json(options.strict)["counts"]}};
}

}  // namespace

std::string WriteSummary::text() const {
  std::ostringstream out;
  const auto& classes = dataset_json["classes"];
  for (const char* side : {"train", "test"}) {
    const auto& s = dataset_json[side];
    out << side << ": " << s["images"].get<int>() << " images (" << s["negatives"].get<int>()
        << " negatives)";
    for (size_t c = 0; c < classes.size(); ++c)
      out << ", " << s["boxes"][c].get<int>() << " " << classes[c].get<std::string>();
    out << "\n";
  }
  out << split.groups.size() << " groups:";
  for (const SplitGroup& g : split.groups)
    out << " " << g.name << "=" << g.images << (g.test ? "(test)" : "");
  out << "\n";
  for (const std::string& w : split.warnings) out << "warning: " << w << "\n";
  return out.str();
}

// Our marker: the dataset.json every dataset we write holds, valid against its schema. --overwrite
// deletes nothing else (a mistyped -o must not take a user's folder with it).
static bool is_our_dataset(const fs::path& folder) {
  std::ifstream in(folder / "dataset.json");
  if (!in) return false;
  try {
    return validate_against_schema(nlohmann::json::parse(in), "dataset.schema.json").empty();
  } catch (const std::exception&) {
    return false;
  }
}

WriteSummary write_darknet_dataset(const PreparedDataset& data, const std::string& out_dir,
                                   const DatasetOptions& options, const WriteOptions& write,
                                   Report& report) {
  if (!report.ok(options.strict))
    throw std::runtime_error(std::to_string(report.errors()) + " error(s), " +
                             std::to_string(report.warnings()) +
                             " warning(s) in the inputs: nothing written");
  const fs::path out = fs::absolute(out_dir).lexically_normal();
  if (fs::exists(out) && !write.overwrite)
    throw std::runtime_error(out.string() + " exists: choose another -o or pass --overwrite");
  if (fs::exists(out) && !is_our_dataset(out))
    throw std::runtime_error(out.string() +
                             " exists and is not a dataset xyolo wrote (no valid dataset.json): "
                             "--overwrite replaces only those; choose another -o");
  if (write.resize && (write.resize->first < 1 || write.resize->second < 1))
    throw std::invalid_argument("--resize needs a positive WxH");

  std::vector<std::string> image_paths(data.images.size());
  std::map<std::string, size_t> claimed;  // every path we write -> image index
  for (size_t i = 0; i < data.images.size(); ++i) {
    const PreparedImage& image = data.images[i];
    image_paths[i] = output_image_path(image);
    for (const std::string& path : {image_paths[i], alexeyab_label_path(image_paths[i]),
                                    pjreddie_label_path(image_paths[i])}) {
      auto [it, fresh] = claimed.emplace(path, i);
      if (!fresh && it->second != i)
        throw InputError({image.source, 0}, "images " + data.images[it->second].name + " and " +
                                                image.name + " would both be written as " + path +
                                                "; rename one");
    }
  }
  WriteSummary summary;
  const bool given_sides =
      std::any_of(data.images.begin(), data.images.end(),
                  [](const PreparedImage& i) { return i.side != PreparedImage::Side::kSplit; });
  if (given_sides) {
    std::map<std::string, SplitGroup> groups;
    for (size_t i = 0; i < data.images.size(); ++i) {
      const bool test = data.images[i].side == PreparedImage::Side::kTest;
      (test ? summary.split.test : summary.split.train).push_back(int(i));
      SplitGroup& g = groups[data.images[i].group];
      g.name = data.images[i].group, ++g.images, g.test = test;
    }
    for (const auto& [name, g] : groups) summary.split.groups.push_back(g);
  } else {
    std::vector<std::string> groups;
    for (const PreparedImage& image : data.images) groups.push_back(image.group);
    summary.split = split_by_groups(groups, options.split);
  }

  remove_leftovers_of_killed_runs(out.string());
  TemporaryFolder temporary{temporary_sibling(out.string(), "partial")};
  fs::remove_all(temporary.path);
  fs::create_directories(temporary.path / "images");
  fs::create_directories(temporary.path / "labels");
  fs::create_directories(temporary.path / "backup");

  Progress progress("write", data.images.size(), options.progress);
  parallel_for(data.images.size(), options.threads, [&](size_t i) {
    const PreparedImage& image = data.images[i];
    const fs::path target = temporary.path / image_paths[i];
    fs::create_directories(target.parent_path());
    try {
      if (options.use_images) place_image(image, target, write);
    } catch (const std::exception& e) {
      report.error(image.where, image.name, -1, "image " + image.source + ": " + e.what());
    }
    const std::string labels = label_text(image.boxes);
    write_text(temporary.path / alexeyab_label_path(image_paths[i]), labels);
    write_text(temporary.path / pjreddie_label_path(image_paths[i]), labels);
    progress.advance();
  });
  progress.finish();
  if (!report.ok(options.strict))
    throw std::runtime_error("images failed to decode or write: nothing written");

  const fs::path list_base = write.absolute_paths ? out : fs::path();
  auto list_text = [&](const std::vector<int>& indices) {
    std::string text;
    for (int i : indices) text += (list_base / image_paths[i]).generic_string() + "\n";
    return text;
  };
  std::string names;
  for (const std::string& name : data.class_names) names += name + "\n";
  write_text(temporary.path / "obj.names", names);
  write_text(temporary.path / "train.txt", list_text(summary.split.train));
  write_text(temporary.path / "test.txt", list_text(summary.split.test));
  const auto path_of = [&](const char* file) { return (list_base / file).generic_string(); };
  write_text(temporary.path / "obj.data",
             "classes = " + std::to_string(data.class_names.size()) +
                 "\ntrain = " + path_of("train.txt") + "\nvalid = " + path_of("test.txt") +
                 "\nnames = " + path_of("obj.names") + "\nbackup = " + path_of("backup") + "/\n");
  summary.dataset_json = dataset_json(data, summary.split, options, write, report);
  for (const SchemaProblem& p :
       validate_against_schema(summary.dataset_json, "dataset.schema.json"))
    throw std::logic_error("dataset.json breaks its schema: " + p.message);  // our own invariant
  write_text(temporary.path / "dataset.json", summary.dataset_json.dump(2) + "\n");
  write_text(temporary.path / "validation.json",
             validation_report_json(data, report, options.strict).dump(2) + "\n");

  if (fs::exists(out)) {
    const fs::path old = temporary_sibling(out.string(), "old");
    fs::rename(out, old);
    fs::rename(temporary.path, out);
    fs::remove_all(old);
  } else {
    fs::create_directories(out.parent_path());
    fs::rename(temporary.path, out);
  }
  temporary.keep = true;
  return summary;
}

}  // namespace xyolo::dataset
