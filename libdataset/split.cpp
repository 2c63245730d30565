#include "xyolo/dataset/split.h"

#include <cmath>
#include <map>
#include <random>
#include <regex>
#include <stdexcept>

#include "xyolo/dataset/readers.h"

namespace xyolo::dataset {
namespace {

// The file name without folder, extension and frame counter: a trailing number, with the camera
// word some recorders put after it ("marvin_ball0013.png" -> "marvin_ball", "rec_0042_upper.png"
// -> "rec"), then its first two '_'/'-' fields ("20190606_r2_cam0_20190606_204236.jpg" ->
// "20190606_r2", a recording session of robocup_ml).
std::string recording_of(const std::string& name) {
  std::string base = name.substr(name.find_last_of('/') + 1);
  base = base.substr(0, base.find('.'));
  static const std::regex frame_counter(R"(([_-]?[0-9]+)([_-][A-Za-z]+)?$)");
  const std::string stripped = std::regex_replace(base, frame_counter, "");
  if (!stripped.empty()) base = stripped;
  const size_t first = base.find_first_of("_-");
  if (first == std::string::npos) return base;
  return base.substr(0, base.find_first_of("_-", first + 1));
}

}  // namespace

std::string group_of(const std::string& name, const std::string& imageset,
                     const SplitOptions& options) {
  const std::string& by = options.group_by;
  if (by == "none") return name;
  if (by == "imageset") {
    if (imageset.empty())
      throw std::invalid_argument("--group-by imageset: the export names no imageset for " + name);
    return imageset;
  }
  if (by == "auto") return imageset.empty() ? recording_of(name) : imageset;
  if (by.rfind("regex:", 0) == 0) {
    std::regex pattern;
    try {
      pattern = std::regex(by.substr(6));
    } catch (const std::regex_error& e) {
      throw std::invalid_argument("--group-by " + by + ": " + e.what());
    }
    std::smatch match;
    if (!std::regex_search(name, match, pattern))
      throw std::invalid_argument("--group-by " + by + " does not match image " + name);
    return match.size() > 1 ? match[1].str() : match[0].str();
  }
  throw std::invalid_argument("--group-by " + by +
                              ": expected auto, imageset, none or regex:PATTERN");
}

Split split_by_groups(const std::vector<std::string>& image_groups, const SplitOptions& options) {
  if (!(options.test_fraction >= 0 && options.test_fraction <= 1))
    throw std::invalid_argument("test fraction must be in [0, 1]");
  std::map<std::string, std::vector<int>> members;
  for (size_t i = 0; i < image_groups.size(); ++i) members[image_groups[i]].push_back(int(i));
  std::vector<std::string> order;
  for (const auto& [name, indices] : members) order.push_back(name);
  // Fisher-Yates with mt19937_64's specified output, not std::shuffle (its algorithm varies).
  std::mt19937_64 rng(options.seed);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);

  const double target = options.test_fraction * double(image_groups.size());
  std::map<std::string, bool> in_test;
  double test_size = 0;
  for (const std::string& name : order) {
    const double size = double(members[name].size());
    const bool closer = std::abs(test_size + size - target) < std::abs(test_size - target);
    const bool leaves_train = in_test.size() + 1 < order.size() || order.size() < 2;
    if (closer && leaves_train) in_test[name] = true, test_size += size;
  }
  if (test_size == 0 && target > 0 &&
      order.size() >= 2) {  // every group too big: take the smallest
    auto smallest = std::min_element(order.begin(), order.end(), [&](auto& a, auto& b) {
      return members[a].size() < members[b].size();
    });
    in_test[*smallest] = true;
  }
  Split split;
  for (const auto& [name, indices] : members) {
    const bool test = in_test.count(name) > 0;
    split.groups.push_back({name, int(indices.size()), test});
    for (int i : indices) (test ? split.test : split.train).push_back(i);
    if (double(indices.size()) > options.large_group_warning * double(image_groups.size()) &&
        members.size() > 1)
      split.warnings.push_back("group '" + name + "' holds " + std::to_string(indices.size()) +
                               " of " + std::to_string(image_groups.size()) + " images (over " +
                               std::to_string(int(options.large_group_warning * 100)) +
                               "%): the split cannot be balanced; consider --group-by");
  }
  size_t single = 0;
  for (const auto& [name, indices] : members) single += indices.size() == 1;
  if (options.group_by != "none" && members.size() >= 10 && 2 * single > members.size())
    split.warnings.push_back(
        std::to_string(single) + " of " + std::to_string(members.size()) +
        " groups hold a single image: the groups look like frames, so frames of one recording "
        "can fall on both sides of the split; give --group-by regex:PATTERN (e.g. "
        "'regex:^([a-z]+_[a-z]+)') or --group-by imageset");
  if (members.size() == 1 && target > 0)
    split.warnings.push_back("all images are in one group ('" + members.begin()->first +
                             "'): nothing goes to test; choose another --group-by");
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.test.begin(), split.test.end());
  return split;
}

}  // namespace xyolo::dataset
