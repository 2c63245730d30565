// The family of networks `xyolo init-cfg --network NAME` writes and `xyolo train` trains, and the
// recipe `xyolo train` uses by default. The choice is measured in docs/accuracy.md: members,
// fold means over 4 session folds of robocup_ml, latency against xyolo-paper.
//
//   const FamilyMember& m = family_member("xyolo-float");
//   XyoloCfgOptions o;  o.classes = 2;
//   std::string cfg = member_cfg(m, o);            // its cfg, with the default recipe's keys
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "xyolo/train/xyolo_cfg.h"

namespace xyolo::train {

// A cfg key the default recipe sets in every [section], added where the section has none.
struct RecipeKey {
  std::string section, key, value;
};

// A member is the paper's layers with some of them XNOR (the README's table says what each costs),
// and the input it trains at.
struct FamilyMember {
  std::string name;
  XnorLayers xnor = XnorLayers::kPaper;
  // 0: the paper's 256x256. Else about this many pixels at the training images' aspect
  // (member_input).
  int input_pixels = 0;
};

// The members, smallest first. xyolo-paper is the paper's network, unchanged.
const std::vector<FamilyMember>& network_family();

// "xyolo-paper, xyolo-float": the members' names, for help texts and errors.
std::string family_names();

// The member `xyolo train` trains when no --cfg or --network is given.
const FamilyMember& default_member();

// Throws std::invalid_argument naming the members when `name` is none of them.
const FamilyMember& family_member(std::string_view name);
bool is_family_member(std::string_view name);

// The default recipe, measured on the folds (docs/accuracy.md): its cfg keys (lr 0.01, burn-in 200,
// the CIoU box loss) and the augmentation preset "light".
const std::vector<RecipeKey>& recipe_keys();
inline constexpr const char* kDefaultAugment = "light";

// The input `member` trains at on images of these sizes: 256x256, or about member.input_pixels
// (at most the median image's) at the images' median width / height within 1:2 and 2:1, each side
// a multiple of 32 (robocup_ml's 608x800: 352x448; 640x480: 448x352; 256x256: 256x256). 256x256
// when no image has a size.
std::pair<int, int> member_input(const FamilyMember& member,
                                 const std::vector<std::pair<int, int>>& image_sizes);

// The member's cfg for o.classes, o.anchors and the input size, with the recipe's keys.
std::string member_cfg(const FamilyMember& member, XyoloCfgOptions o);

}  // namespace xyolo::train
