#include "xyolo/train/family.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace xyolo::train {

const std::vector<FamilyMember>& network_family() {
  static const std::vector<FamilyMember> family = {
      {"xyolo-paper", XnorLayers::kPaper},  // the paper's xYOLO (examples/xyolo.cfg)
      // The same layers in float: the default. Fine-tuned from its 256x256 base on robocup_ml's
      // 608x800 frames for 15 minutes, it scored 37.7% at 256x256, 47.4% at 288x384 and 54.1%
      // at 352x448 (2.4x the pixels, 2.5x xyolo-paper's latency, the family's bar being 3x) on
      // the 4 folds, each above the one before on every fold; the frames' aspect at 256x256's
      // pixels (224x288) 36.5%, across it (288x224) 38.3% (docs/accuracy.md).
      {"xyolo-float", XnorLayers::kNone, 352 * 448},
  };
  return family;
}

const FamilyMember& default_member() {
  return family_member("xyolo-float");
}

bool is_family_member(std::string_view name) {
  for (const auto& m : network_family())
    if (m.name == name) return true;
  return false;
}

std::string family_names() {
  std::string names;
  for (const auto& m : network_family()) names += (names.empty() ? "" : ", ") + m.name;
  return names;
}

const FamilyMember& family_member(std::string_view name) {
  for (const auto& m : network_family())
    if (m.name == name) return m;
  throw std::invalid_argument("no network " + std::string(name) + " in the family (" +
                              family_names() + "), and no such cfg file");
}

std::pair<int, int> member_input(const FamilyMember& member,
                                 const std::vector<std::pair<int, int>>& image_sizes) {
  std::vector<double> aspects, areas;
  for (const auto& [width, height] : image_sizes)
    if (width > 0 && height > 0)
      aspects.push_back(double(width) / height), areas.push_back(double(width) * height);
  if (member.input_pixels == 0 || aspects.empty())
    return {XyoloCfgOptions{}.width, XyoloCfgOptions{}.height};
  const auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  // Within 1:2 and 2:1, so that a panorama's input stays a picture, not a strip; and no more
  // pixels than the images have (upscaling adds time, not detail: --resize 256x256 trains at 256).
  const double aspect = std::clamp(median(aspects), .5, 2.);
  const double pixels = std::min(double(member.input_pixels), median(areas));
  const auto side = [](double length) { return std::max(32, int(std::lround(length / 32)) * 32); };
  return {side(std::sqrt(pixels * aspect)), side(std::sqrt(pixels / aspect))};
}

const std::vector<RecipeKey>& recipe_keys() {
  // Fold means on robocup_ml (docs/accuracy.md). Screening, 5 minutes: lr 0.01 with burn-in 200
  // and light augmentation took the paper's network from 0.0% to 2.0%, and without XNOR to 12.5%.
  // AlexeyAB's CIoU box loss (iou_normalizer 0.07, his yolov4 cfgs' value) then took xyolo-float
  // from 17.7% to 32.4% in 15 minutes, and xyolo-paper from 5.8% to 16.3% in 5.
  static const std::vector<RecipeKey> keys = {{"net", "learning_rate", "0.01"},
                                              {"net", "burn_in", "200"},
                                              {"yolo", "iou_loss", "ciou"},
                                              {"yolo", "iou_normalizer", "0.07"}};
  return keys;
}

std::string member_cfg(const FamilyMember& member, XyoloCfgOptions o) {
  o.xnor = member.xnor;
  std::string cfg = xyolo_cfg(o);
  for (const RecipeKey& k : recipe_keys()) set_cfg_key(cfg, k.section, -1, k.key, k.value);
  return "# " + member.name + " (xyolo init-cfg --network " + member.name +
         "), with xyolo train's default recipe; train it with --augment " + kDefaultAugment +
         " as xyolo train does by default\n" + cfg;
}

}  // namespace xyolo::train
