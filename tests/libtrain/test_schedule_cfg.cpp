// The budget's plan, the cfg generator, anchors, initialisation and --init-from.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "test_support.h"

#include "xyolo/dataset/anchors.h"
#include "xyolo/infer/cfg.h"
#include "xyolo/infer/layer.h"
#include "xyolo/train/augment_from_cfg.h"
#include "xyolo/train/family.h"
#include "xyolo/train/init.h"
#include "xyolo/train/loss_curve.h"
#include "xyolo/train/schedule.h"
#include "xyolo/train/xyolo_cfg.h"

using namespace xyolo;
using namespace xyolo::train;
using xyolo::testing::message_of;

namespace {

infer::Network network_of(const std::string& text) {
  return infer::Network::from_cfg(infer::parse_cfg(text, "test.cfg"));
}

std::string read_source_file(const std::string& relative) {
  return xyolo::testing::read_text(std::filesystem::path(xyolo::testing::source_dir()) / relative);
}

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(Schedule, IterationsThatFit) {
  EXPECT_EQ(iterations_in_budget(100, 0.1, 20), 1020);
  EXPECT_EQ(iterations_in_budget(0.05, 0.1, 20), 21) << "always at least one more";
  EXPECT_EQ(iterations_in_budget(-5, 0.1, 20), 21);
}

TEST(Schedule, ThePapersFractionsOnThePlan) {
  infer::NetOptions cfg;
  cfg.max_batches = 6000, cfg.burn_in = 1000, cfg.steps = {4800, 5400};
  const infer::NetOptions plan = scale_schedule(cfg, 3000);
  EXPECT_EQ(plan.max_batches, 3000);
  EXPECT_EQ(plan.steps, (std::vector<int>{2400, 2700})) << "80% and 90%";
  EXPECT_EQ(plan.burn_in, 500) << "burn-in capped at a sixth of the plan";
  EXPECT_EQ(scale_schedule(cfg, 12000).burn_in, 1000) << "else kept as an iteration count";
  EXPECT_EQ(scale_schedule(cfg, 300).burn_in, 100) << "never under 100 iterations";
  EXPECT_EQ(scale_schedule(cfg, 40).burn_in, 40) << "or the whole of a shorter plan";
  EXPECT_EQ(scale_schedule(cfg, 12000).steps, (std::vector<int>{9600, 10800}));
}

TEST(XyoloCfg, ClassesFiltersAnchorsAndXnorLayers) {
  XyoloCfgOptions o;
  o.classes = 3;
  o.width = o.height = 320;
  o.anchors = {{2, 2}, {4, 3}, {8, 8}, {12, 20}, {30, 30}, {60, 90}};
  const std::string text = xyolo_cfg(o);
  infer::Network net = network_of(text);
  EXPECT_EQ(net.options().width, 320);
  int heads = 0;
  for (size_t i = 0; i < net.layers().size(); ++i)
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(net.layers()[i].get())) {
      ++heads;
      EXPECT_EQ(yolo->classes, 3);
      EXPECT_EQ(yolo->anchors, (std::vector<float>{2, 2, 4, 3, 8, 8, 12, 20, 30, 30, 60, 90}));
      EXPECT_EQ(yolo->in_shapes[0].c, (3 + 5) * 3) << "filters = (classes + 5) x masks";
    }
  EXPECT_EQ(heads, 2);
  EXPECT_EQ(count_of(text, "xnor=1"), 4) << "the paper's m, n, o, p";
  o.xnor = XnorLayers::kFloatP;
  EXPECT_EQ(count_of(xyolo_cfg(o), "xnor=1"), 3);
  o.xnor = XnorLayers::kNone;
  EXPECT_EQ(count_of(xyolo_cfg(o), "xnor=1"), 0);
  EXPECT_EQ(std::string(xyolo_cfg({})), std::string(xyolo_example_cfg()))
      << "2 classes and the example's anchors give the example back";
  o.anchors.pop_back();
  EXPECT_THROW(xyolo_cfg(o), std::invalid_argument);
}

// The family: the default member's cfg is the paper's network without XNOR layers, with the
// default recipe's keys; xyolo-paper keeps its four XNOR layers; an unknown name lists the members.
TEST(Family, MembersAndTheDefaultRecipe) {
  EXPECT_EQ(default_member().name, "xyolo-float");
  XyoloCfgOptions o;
  const std::string float_cfg = member_cfg(default_member(), o);
  EXPECT_EQ(count_of(float_cfg, "xnor=1"), 0);
  EXPECT_EQ(count_of(float_cfg, "learning_rate=0.01\n"), 1);
  EXPECT_EQ(count_of(float_cfg, "burn_in=200\n"), 1);
  infer::Network net = network_of(float_cfg);
  EXPECT_FLOAT_EQ(net.options().learning_rate, 0.01f);
  EXPECT_EQ(net.options().burn_in, 200);
  // The recipe's CIoU box loss (docs/accuracy.md), in both heads.
  EXPECT_EQ(count_of(float_cfg, "iou_loss=ciou\n"), 2);
  EXPECT_EQ(count_of(float_cfg, "iou_normalizer=0.07\n"), 2);
  int ciou_heads = 0;
  for (const auto& layer : net.layers())
    if (const auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get()))
      ciou_heads += yolo->iou_loss == infer::IouLoss::ciou && yolo->iou_normalizer == 0.07f;
  EXPECT_EQ(ciou_heads, 2);
  const std::string paper_cfg = member_cfg(family_member("xyolo-paper"), o);
  EXPECT_EQ(count_of(paper_cfg, "xnor=1"), 4);
  EXPECT_EQ(count_of(paper_cfg, "iou_loss=ciou\n"), 2) << "the same recipe";
  EXPECT_EQ(count_of(paper_cfg, "learning_rate=0.01\n"), 1);
  EXPECT_EQ(network_of(paper_cfg).layers().size(), net.layers().size());
  EXPECT_EQ(message_of<std::invalid_argument>([] { family_member("xyolo-huge"); }),
            "no network xyolo-huge in the family (xyolo-paper, xyolo-float), and no such cfg file");
  EXPECT_TRUE(is_family_member("xyolo-paper"));
  EXPECT_FALSE(is_family_member("examples/xyolo.cfg"));
}

// The default member trains at about 352x448's pixels in the shape of its images (the median
// image's, within 1:2 and 2:1; no more pixels than they have), sides a multiple of 32;
// xyolo-paper at the paper's 256x256 whatever the images.
TEST(Family, TheDefaultMemberTrainsAtItsImagesAspect) {
  const FamilyMember& xyolo_float = default_member();
  using Size = std::pair<int, int>;
  EXPECT_EQ(member_input(xyolo_float, {{608, 800}, {608, 800}, {640, 480}}), Size(352, 448));
  EXPECT_EQ(member_input(xyolo_float, {{640, 480}}), Size(448, 352));
  EXPECT_EQ(member_input(xyolo_float, {{416, 320}, {0, 0}}), Size(416, 320))
      << "unknown: left out; no more pixels than the image";
  EXPECT_EQ(member_input(xyolo_float, {{500, 500}}), Size(384, 384));
  EXPECT_EQ(member_input(xyolo_float, {{256, 256}}), Size(256, 256)) << "not upscaled";
  EXPECT_EQ(member_input(xyolo_float, {{128, 96}}), Size(128, 96));
  EXPECT_EQ(member_input(xyolo_float, {{4000, 10}}), Size(288, 128)) << "at most 2:1";
  EXPECT_EQ(member_input(xyolo_float, {}), Size(256, 256));
  EXPECT_EQ(member_input(family_member("xyolo-paper"), {{608, 800}}), Size(256, 256));
}

TEST(Family, CfgKeysAreSetInTheirSections) {
  std::string cfg =
      "[net]\nwidth=256\n\n[convolutional]\nfilters = 2\n# filters=5\n\n[convolutional]\n"
      "filters=4\n\n[yolo]\nclasses=2\n";
  EXPECT_EQ(set_cfg_key(cfg, "convolutional", 1, "filters", "8"), 1);
  EXPECT_EQ(set_cfg_key(cfg, "yolo", -1, "iou_loss", "ciou"), 1) << "added where missing";
  EXPECT_EQ(set_cfg_key(cfg, "net", -1, "width", "320"), 1);
  EXPECT_EQ(set_cfg_key(cfg, "convolutional", 2, "filters", "8"), 0) << "there is no third";
  EXPECT_EQ(cfg,
            "[net]\nwidth=320\n\n[convolutional]\nfilters = 2\n# filters=5\n\n[convolutional]\n"
            "filters=8\n\n[yolo]\niou_loss=ciou\nclasses=2\n");
  EXPECT_EQ(set_cfg_key(cfg, "convolutional", -1, "filters", "3"), 2) << "every one";
  EXPECT_EQ(cfg.find("# filters=3"), std::string::npos) << "comments are left alone";
}

// The default recipe's augmentation, "light" (examples/augment-light.yaml built in): small jitter,
// mild colour, none of the mission's blur, shadows or sunlight; "cfg" and "" read the cfg's keys.
TEST(Family, TheLightAugmentationPreset) {
  const infer::Network net = network_of(member_cfg(default_member(), {}));
  const dataset::AugmentConfig light = training_augment("light", net);
  EXPECT_DOUBLE_EQ(light.geometric.jitter, 0.1);
  EXPECT_DOUBLE_EQ(light.photometric.hue, 0.05);
  EXPECT_DOUBLE_EQ(light.motion_blur.probability, 0);
  EXPECT_DOUBLE_EQ(light.shadows.probability, 0);
  EXPECT_DOUBLE_EQ(light.sunlight.probability, 0);
  EXPECT_EQ(light.output.width, 256);
  const dataset::AugmentConfig file = training_augment(
      (std::filesystem::path(xyolo::testing::source_dir()) / "examples/augment-light.yaml")
          .string(),
      net);
  EXPECT_DOUBLE_EQ(file.geometric.jitter, light.geometric.jitter);
  EXPECT_DOUBLE_EQ(file.photometric.saturation, light.photometric.saturation);
  const dataset::AugmentConfig cfg = training_augment("cfg", net);
  EXPECT_FLOAT_EQ(float(cfg.geometric.jitter), 0.3f) << "the cfg's [yolo] jitter";
  EXPECT_FLOAT_EQ(float(training_augment("", net).geometric.jitter), 0.3f);
}

// Another network's cfg adapted the same way: a member with three heads and nine anchors.
TEST(XyoloCfg, AnotherNetworkWithThreeHeads) {
  XyoloCfgOptions o;
  o.base = read_source_file("examples/xyolo-3head.cfg");
  EXPECT_EQ(anchor_count(o.base), 9);
  EXPECT_EQ(anchor_count(xyolo_example_cfg()), 6);
  o.classes = 4;
  o.width = 288, o.height = 384;
  for (int k = 1; k <= 9; ++k) o.anchors.push_back({double(2 * k), double(3 * k)});
  infer::Network net = network_of(xyolo_cfg(o));
  EXPECT_EQ(net.options().width, 288);
  EXPECT_EQ(net.options().height, 384);
  int heads = 0;
  for (const auto& layer : net.layers())
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get())) {
      ++heads;
      EXPECT_EQ(yolo->classes, 4);
      EXPECT_EQ(yolo->anchors.size(), 18u);
      EXPECT_EQ(yolo->anchors[16], 18);
      EXPECT_EQ(yolo->in_shapes[0].c, (4 + 5) * 3);
    }
  EXPECT_EQ(heads, 3);
  o.anchors.resize(7);
  EXPECT_EQ(message_of<std::invalid_argument>([&] { xyolo_cfg(o); }),
            "the network's 3 [yolo] heads cannot share 7 anchors: give a multiple of 3");
}

// Another anchor count (a sweep's `anchors`, init-cfg --anchors): shared evenly among the heads,
// the coarse head (the base's larger anchors, mask 3,4,5) keeping the larger ones.
TEST(XyoloCfg, AnotherAnchorCountIsSharedAmongTheHeads) {
  XyoloCfgOptions o;
  o.anchors = {{2, 2}, {4, 3}, {8, 8}, {30, 30}};
  const std::string four = xyolo_cfg(o);
  EXPECT_EQ(anchor_count(four), 4);
  infer::Network net = network_of(four);
  std::vector<std::vector<int>> masks;
  for (const auto& layer : net.layers())
    if (auto* yolo = dynamic_cast<const infer::YoloLayer*>(layer.get())) {
      masks.push_back(yolo->mask);
      EXPECT_EQ(yolo->anchors, (std::vector<float>{2, 2, 4, 3, 8, 8, 30, 30}));
      EXPECT_EQ(yolo->in_shapes[0].c, (2 + 5) * 2);
    }
  EXPECT_EQ(masks, (std::vector<std::vector<int>>{{2, 3}, {0, 1}}));
  for (int k = 7; k <= 10; ++k) o.anchors.push_back({double(8 * k), double(8 * k)});
  EXPECT_EQ(anchor_count(xyolo_cfg(o)), 8);
  EXPECT_NO_THROW(network_of(xyolo_cfg(o)));
  o.anchors.pop_back();
  EXPECT_EQ(message_of<std::invalid_argument>([&] { xyolo_cfg(o); }),
            "the network's 2 [yolo] heads cannot share 7 anchors: give a multiple of 2");
}

TEST(Anchors, KMeansFindsTheClusters) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> jitter(1, .05);
  const std::vector<dataset::BoxSize> truth = {{4, 4}, {10, 20}, {40, 30}};
  std::vector<dataset::BoxSize> sizes;
  for (int i = 0; i < 300; ++i) {
    const auto t = truth[size_t(i % 3)];
    sizes.push_back({t.w * jitter(rng), t.h * jitter(rng)});
  }
  const dataset::Anchors a = dataset::kmeans_anchors(sizes, 3);
  ASSERT_EQ(a.anchors.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.anchors[k].w, truth[k].w, truth[k].w * .05) << k;
    EXPECT_NEAR(a.anchors[k].h, truth[k].h, truth[k].h * .05) << k;
  }
  EXPECT_GT(a.average_iou, .85);
  EXPECT_NEAR(dataset::shape_iou({2, 2}, {4, 4}), .25, 1e-12);
  EXPECT_THROW(dataset::kmeans_anchors({{1, 1}}, 2), std::invalid_argument);
  EXPECT_THROW(dataset::kmeans_anchors({{1, 1}, {0, 1}}, 1), std::invalid_argument);
}

TEST(Init, DarknetsInitialisationAndInitFrom) {
  infer::Network net = network_of(xyolo_cfg({}));
  initialize_like_darknet(net, 7);
  auto* first = dynamic_cast<infer::ConvolutionalLayer*>(net.layers()[0].get());
  double squares = 0;
  for (float w : first->weights) squares += double(w) * w;
  // 2 filters x 27 weights, sqrt(2/27) x N(0,1): mean square 2/27, loosely.
  EXPECT_NEAR(squares / double(first->weights.size()), 2.0 / 27, 0.05);
  EXPECT_EQ(first->scales, (std::vector<float>{1, 1}));
  EXPECT_EQ(first->biases, (std::vector<float>{0, 0}));

  XyoloCfgOptions three;
  three.classes = 3;
  infer::Network target = network_of(xyolo_cfg(three));
  initialize_like_darknet(target, 8);
  const InitFromReport report = init_from(target, net);
  EXPECT_EQ(report.loaded, 11) << report.description;
  EXPECT_EQ(report.reinitialized, 2) << "the two heads' output layers have other shapes";
  auto* copied = dynamic_cast<infer::ConvolutionalLayer*>(target.layers()[0].get());
  EXPECT_EQ(copied->weights, first->weights);
  EXPECT_NE(report.description.find("(24x"), std::string::npos) << report.description;
}

TEST(Criteria, FromAKnownGoodRun) {
  LossCurve good;
  for (int i = 1; i <= 100; ++i)
    good.iteration.push_back(i), good.loss.push_back(10.0 / i), good.avg_loss.push_back(10.0 / i);
  const Criteria c = criteria_from_run(good, 20, 1.1);
  EXPECT_NEAR(c.burn_in_loss, 1.1 * 10.0 / 20, 1e-12);
  EXPECT_NEAR(c.final_loss, 1.1 * 10.0 / 100, 1e-12);
  EXPECT_THROW(criteria_from_run(good, 200, 1.1), std::runtime_error);
}
