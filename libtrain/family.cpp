#include "xyolo/train/family.h"

#include <stdexcept>

namespace xyolo::train {

const std::vector<FamilyMember>& network_family() {
  // xyolo-float learns boxes with AlexeyAB's CIoU loss: 15-minute fold mean from scratch 17.7% ->
  // 32.4% on robocup_ml (docs/accuracy.md, sessions 12-13); iou_normalizer 0.07 is his yolov4
  // cfgs' value.
  // xyolo-paper keeps the paper's loss, so that the paper's early-abort criteria judge it.
  static const std::vector<FamilyMember> family = {
      {"xyolo-paper", XnorLayers::kPaper, {}},  // the paper's xYOLO (examples/xyolo.cfg)
      {"xyolo-float",
       XnorLayers::kNone,
       {{"yolo", "iou_loss", "ciou"}, {"yolo", "iou_normalizer", "0.07"}}},  // the default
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

std::vector<RecipeKey> recipe_keys(const FamilyMember& member) {
  // Screening, 5-minute runs, fold means (docs/accuracy.md): lr 0.01 with burn-in 200 and light
  // augmentation took the paper's network from 0.0% to 2.0%, and without XNOR to 12.5%.
  std::vector<RecipeKey> keys = {{"net", "learning_rate", "0.01"}, {"net", "burn_in", "200"}};
  keys.insert(keys.end(), member.recipe.begin(), member.recipe.end());
  return keys;
}

std::string member_cfg(const FamilyMember& member, XyoloCfgOptions o) {
  o.xnor = member.xnor;
  std::string cfg = xyolo_cfg(o);
  for (const RecipeKey& k : recipe_keys(member)) set_cfg_key(cfg, k.section, -1, k.key, k.value);
  return "# " + member.name + " (xyolo init-cfg --network " + member.name +
         "), with xyolo train's default recipe; train it with --augment " + kDefaultAugment +
         " as xyolo train does by default\n" + cfg;
}

}  // namespace xyolo::train
