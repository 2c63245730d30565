// The evaluator against hand-computed cases of AlexeyAB's `detector map` rules.
#include <gtest/gtest.h>

#include "xyolo/infer/evaluate.h"

using namespace xyolo::infer;

namespace {

const std::vector<std::string> kNames = {"ball", "goalpost"};
const Box kA{10, 10, 20, 20}, kB{12, 10, 22, 20};  // IoU(A, B) = 80/120 = 0.667

Detection det(int cls, float confidence, Box box) {
  return {cls, confidence, box};
}

}  // namespace

TEST(Evaluate, PerfectDetection) {
  const Evaluation e = evaluate({{{det(0, .9f, kA)}, {{0, kA}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.per_class[0].ap, 1);
  EXPECT_DOUBLE_EQ(e.per_class[1].ap, 0) << "a class without truths scores 0, as AlexeyAB's does";
  EXPECT_DOUBLE_EQ(e.map, .5);
  EXPECT_EQ(e.tp, 1);
  EXPECT_DOUBLE_EQ(e.precision, 1);
  EXPECT_DOUBLE_EQ(e.recall, 1);
  EXPECT_DOUBLE_EQ(e.f1, 1);
  EXPECT_DOUBLE_EQ(e.average_iou, 1);
}

TEST(Evaluate, DuplicateIsAFalsePositive) {
  // Ranks: TP (1/1), FP (1/2); recall 1 throughout: AP = 1. At .25: P = 1/2, R = 1.
  const Evaluation e = evaluate({{{det(0, .9f, kA), det(0, .8f, kA)}, {{0, kA}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.per_class[0].ap, 1);
  EXPECT_EQ(e.tp, 1);
  EXPECT_EQ(e.fp, 1);
  EXPECT_DOUBLE_EQ(e.precision, .5);
  EXPECT_DOUBLE_EQ(e.average_iou, .5) << "sum of TP IoUs over TP + FP";
}

TEST(Evaluate, ATruthMatchedTwiceHasNoFallback) {
  // Two truths A and B; both detections are closest to A. The second is FP although it overlaps B
  // by 0.667: recall .5, precisions 1 then .5 -> AP = .5.
  const Box near_a{10, 10, 20, 20.5f};  // IoU with A 0.95, with B 0.63
  const Evaluation e =
      evaluate({{{det(0, .9f, kA), det(0, .8f, near_a)}, {{0, kA}, {0, kB}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.per_class[0].ap, .5);
  EXPECT_EQ(e.tp, 1);
  EXPECT_EQ(e.fp, 1);
  EXPECT_EQ(e.fn, 1);
  EXPECT_DOUBLE_EQ(e.recall, .5);
}

TEST(Evaluate, RankOrderDecidesWhoTakesTheTruth) {
  // The low-confidence detection comes first in detector order: for AP the higher-ranked one takes
  // the truth; at thresh the earlier one (below .25) has taken it, so the confident one is FP.
  const Evaluation e = evaluate({{{det(0, .1f, kA), det(0, .9f, kA)}, {{0, kA}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.per_class[0].ap, 1);
  EXPECT_EQ(e.tp, 0);
  EXPECT_EQ(e.fp, 1);
}

TEST(Evaluate, WrongClassNoDetectionsNoTruthsDegenerateBoxes) {
  Evaluation e = evaluate({{{det(1, .9f, kA)}, {{0, kA}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.map, 0) << "a goal post on a ball is no match";
  EXPECT_EQ(e.fp, 1);
  EXPECT_EQ(e.fn, 1);
  e = evaluate({{{}, {{0, kA}}}}, kNames);
  EXPECT_DOUBLE_EQ(e.map, 0);
  EXPECT_DOUBLE_EQ(e.precision, 0);
  EXPECT_DOUBLE_EQ(e.f1, 0);
  e = evaluate({{{det(0, .9f, kA)}, {}}}, kNames);
  EXPECT_DOUBLE_EQ(e.map, 0);
  EXPECT_EQ(e.fp, 1);
  e = evaluate({}, kNames);
  EXPECT_DOUBLE_EQ(e.map, 0);
  const Box point{15, 15, 15, 15};
  EXPECT_FLOAT_EQ(iou(point, point), 0) << "no area, no overlap (Darknet's box_iou gave 5090 here)";
  e = evaluate({{{det(0, .9f, point)}, {{0, point}}}}, kNames);
  EXPECT_EQ(e.tp, 0);
  EXPECT_DOUBLE_EQ(e.map, 0);
}

TEST(Evaluate, ElevenPointAndAllPointInterpolation) {
  // Ranks over 2 truths: TP (p 1, r .5), FP (p .5, r .5), TP (p 2/3, r 1).
  // All-point: .5 * 1 + .5 * 2/3 = 5/6. 11-point: r 0...5 -> 1 (6 points), .6...1 -> 2/3 (5
  // points).
  const Box c{50, 50, 60, 60}, far{100, 100, 110, 110};
  const std::vector<ImageEvaluation> images = {
      {{det(0, .9f, kA), det(0, .8f, far), det(0, .7f, c)}, {{0, kA}, {0, c}}}};
  EXPECT_NEAR(evaluate(images, kNames).per_class[0].ap, 5.0 / 6, 1e-12);
  EvaluationOptions voc;
  voc.points = 11;
  EXPECT_NEAR(evaluate(images, kNames, voc).per_class[0].ap, (6 + 5 * 2.0 / 3) / 11, 1e-12);
}

TEST(Evaluate, EachClassHasItsPrecisionRecallCurveAndItsBestF1Point) {
  // Ball: TP at .9, FP at .6, TP at .3 over 2 truths; the goal post's detection is not on it.
  const Box far{100, 100, 110, 110};
  const Evaluation e = evaluate({{{det(0, .9f, kA), det(0, .6f, far), det(1, .5f, kA)}, {{0, kA}}},
                                 {{det(0, .3f, kB)}, {{0, kB}}}},
                                kNames);
  const std::vector<PrPoint>& curve = e.per_class[0].curve;
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_FLOAT_EQ(curve[0].confidence, .9f);
  EXPECT_DOUBLE_EQ(curve[0].precision, 1);
  EXPECT_DOUBLE_EQ(curve[0].recall, .5);
  EXPECT_DOUBLE_EQ(curve[1].precision, .5);
  EXPECT_DOUBLE_EQ(curve[2].precision, 2.0 / 3);
  EXPECT_DOUBLE_EQ(curve[2].recall, 1);
  // F1: 2/3 at .9, 1/2 at .6, 4/5 at .3.
  EXPECT_FLOAT_EQ(best_f1_point(curve).confidence, .3f);
  EXPECT_EQ(e.per_class[1].curve.size(), 1u);
  EXPECT_EQ(best_f1_point({}).confidence, 0);
}
