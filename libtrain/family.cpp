#include "xyolo/train/family.h"

#include <stdexcept>

namespace xyolo::train {

const std::vector<FamilyMember>& network_family() {
  static const std::vector<FamilyMember> family = {
      {"xyolo-paper", XnorLayers::kPaper},  // the paper's xYOLO (examples/xyolo.cfg)
      {"xyolo-float", XnorLayers::kNone},   // the same layers in float: the default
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
