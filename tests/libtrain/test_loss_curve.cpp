#include <chrono>
#include <cmath>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "xyolo/train/loss_curve.h"

using namespace xyolo::train;

namespace {

// A Darknet-style log for t = 1..n of avg(full-rate iterations), with optional noise and spikes on
// the raw loss. The truth runs on the predictor's clock: iterations at the full learning rate,
// t - 0.8 burn_in after Darknet's burn-in (rate x (t / burn_in)^4); held at avg(1) before that.
double full_rate(double t, int burn_in) {
  return std::max(1.0, t - 0.8 * burn_in);
}

LossCurve curve(const std::function<double(double)>& avg, int n, int burn_in, double noise = 0,
                uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0, noise > 0 ? noise : 1);
  LossCurve c;
  for (int t = 1; t <= n; ++t) {
    c.iteration.push_back(t);
    double v = avg(full_rate(t, burn_in)) + (noise > 0 ? gauss(rng) : 0);
    if (noise > 0 && t % 97 == 0) v *= 3;  // spikes
    c.avg_loss.push_back(v);
    c.loss.push_back(v);
  }
  return c;
}

}  // namespace

TEST(LossCurve, ReadsBothDarknetsAndOurCsv) {
  const LossCurve pj = parse_loss_curve(
      "Loaded: 0.000337 seconds\nRegion 16 Avg IOU: 0.1, Class: 0.6\n12: 6.922886, 69.682121 avg, "
      "0.001000 rate, "
      "1.843538 seconds, 768 images\n13: 6.5, 63.4 avg, 0.001000 rate, 1.8 seconds, 832 "
      "images\n14: garbled, x\n",
      "pj.log");
  EXPECT_EQ(pj.format, "darknet");
  EXPECT_EQ(pj.iteration, (std::vector<int>{12, 13}));
  EXPECT_DOUBLE_EQ(pj.avg_loss[0], 69.682121);
  EXPECT_EQ(pj.unreadable_lines, std::vector<int>{})
      << "'14: garbled' has no number after the colon";
  const LossCurve ab = parse_loss_curve(
      " 1000: 5.23, 5.40 avg loss, 0.001000 rate, 2.3 seconds, 64000 images, 1.2 hours left\n "
      "1001: 5.1, 5.39 avg loss, "
      "0.001 rate, 2.3 seconds, 64064 images, 1.2 hours left\n 1002: 5.0, oops avg loss\n",
      "ab.log");
  EXPECT_EQ(ab.format, "alexeyab");
  EXPECT_EQ(ab.iteration.size(), 2u);
  EXPECT_EQ(ab.unreadable_lines, std::vector<int>{3});
  const LossCurve ours = parse_loss_curve(
      "iteration,images,loss,avg_loss,lr,images_per_s,elapsed_s,map50\n1,64,9.5,9.5,0,800,0.1,\n2,"
      "128,9.0,9.45,0,800,0.2,0.01\nbad\n",
      "loss.csv");
  EXPECT_EQ(ours.format, "xyolo");
  EXPECT_EQ(ours.avg_loss, (std::vector<double>{9.5, 9.45}));
  EXPECT_EQ(ours.unreadable_lines, std::vector<int>{4});
  EXPECT_EQ(ours.validation_map, (std::vector<std::pair<int, double>>{{2, 0.01}}))
      << "map50 only where the row has one";
  EXPECT_THROW(parse_loss_curve("nothing here\n", "x.log"), std::runtime_error);
}

// Issue 19: what the fuzzer and hostile logs bring. An iteration past int's range is a line that
// did not parse (std::stoi threw std::out_of_range through loss-check before), a CSV row with a
// bad field adds nothing, and a stream is read as its text is.
TEST(LossCurve, HostileLinesAreUnreadableNotErrors) {
  const LossCurve pj = parse_loss_curve(
      "99999999999: 1.0, 2.0 avg, 0.001 rate, 1 seconds, 64 images\n"
      "3: 1.0, 2.0 avg, 0.001 rate, 1 seconds, 64 images\n",
      "pj.log");
  EXPECT_EQ(pj.iteration, std::vector<int>{3});
  EXPECT_EQ(pj.unreadable_lines, std::vector<int>{1});
  const LossCurve ours = parse_loss_curve(
      "iteration,images,loss,avg_loss,lr,images_per_s,elapsed_s,map50\n"
      "99999999999,64,9.5,9.5,0,800,0.1,\n1,64,9.5,9.5,0,800,0.1,1e999x\n2,64,9,9,0,800,0.1,\n",
      "loss.csv");
  EXPECT_EQ(ours.iteration, std::vector<int>{2});
  EXPECT_EQ(ours.loss.size(), 1u) << "a bad row adds to none of the columns";
  EXPECT_EQ(ours.unreadable_lines, (std::vector<int>{2, 3}));
  std::istringstream stream(" 7: 1.5, 1.6 avg loss, 0.001 rate, 1 seconds, 64 images\n");
  EXPECT_EQ(parse_loss_curve(stream, "stream.log").format, "alexeyab");
}

TEST(LossCurve, RecoversKnownCurves) {
  // pow3: 1.2 + 30 t^-0.6, observed to 2000, predicted at 6000.
  const auto pow3 = [](double t) { return 1.2 + 30 * std::pow(t, -0.6); };
  Prediction p = predict_final_loss(curve(pow3, 2000, 100), 6000, 100);
  EXPECT_EQ(p.family, "pow3");
  EXPECT_NEAR(p.mid, pow3(full_rate(6000, 100)), 0.02 * pow3(full_rate(6000, 100)));
  // exp3: 2 + 5 exp(-0.002 t).
  const auto exp3 = [](double t) { return 2 + 5 * std::exp(-0.002 * t); };
  p = predict_final_loss(curve(exp3, 2000, 100), 6000, 100);
  EXPECT_EQ(p.family, "exp3");
  EXPECT_NEAR(p.mid, exp3(full_rate(6000, 100)), 0.02 * exp3(full_rate(6000, 100)));
}

TEST(LossCurve, NoisyAndSpikyCurvesKeepTheTruthInTheInterval) {
  const auto pow3 = [](double t) { return 1.4 + 25 * std::pow(t, -0.5); };
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Prediction p = predict_final_loss(curve(pow3, 2000, 100, 0.1, seed), 6000, 100);
    const double truth = pow3(full_rate(6000, 100));
    EXPECT_NEAR(p.mid, truth, 0.1 * truth) << "seed " << seed;
    EXPECT_LE(p.low, truth) << "seed " << seed;
    EXPECT_GE(p.high, truth) << "seed " << seed;
  }
}

TEST(LossCurve, Verdicts) {
  const Criteria paper;
  // 2.46 at the end of burn-in (200 iterations at the full rate), 1.04 at 6,000.
  const auto good = [](double t) { return 0.8 + 40 * std::pow(t, -0.6); };
  Verdict v = judge(curve(good, 2000, 1000, 0.02), 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "continue") << v.reason;
  EXPECT_GE(v.probability, 0.95);
  const auto stuck = [](double t) { return 2.8 + 10 * std::pow(t, -0.5); };  // ends near 2.9
  v = judge(curve(stuck, 2000, 1000, 0.02), 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "abort") << v.reason;
  const auto high = [](double t) { return 7 + 10 * std::pow(t, -0.5); };  // above 6 at burn-in end
  v = judge(curve(high, 2000, 1000), 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "abort");
  EXPECT_DOUBLE_EQ(v.probability, 1);
  EXPECT_NE(v.reason.find("end of burn-in"), std::string::npos);
  v = judge(curve(good, 500, 1000), 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "uncertain") << "never a verdict during burn-in";
  v = judge(curve(good, 1005, 1000), 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "uncertain") << "5 points after burn-in: too short";
  LossCurve nan = curve(good, 1500, 1000);
  nan.avg_loss[1200] = NAN;
  v = judge(nan, 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "abort");
  EXPECT_NE(v.reason.find("NaN"), std::string::npos);
}

TEST(LossCurve, AVerdictOnASixThousandIterationLogIsFast) {
  const LossCurve c =
      curve([](double t) { return 1.0 + 40 * std::pow(t, -0.6); }, 6000, 1000, 0.05);
  const auto start = std::chrono::steady_clock::now();
  const Verdict v = judge(c, 6000, 1000, {});
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(v.verdict.empty());
  EXPECT_LT(ms, 500) << "target 50 ms (recorded in docs/benchmarks.md); this bound keeps a loaded "
                        "CI machine green";
  std::printf("verdict on 6,000 iterations: %.1f ms\n", ms);
}

// A learning-rate step ahead: the families predict the loss at the step, the measured drop (x0.91)
// takes it to the end, and its spread widens the interval; a step already behind the last point
// changes nothing; neither does one at or after the planned end.
TEST(LossCurve, ALearningRateStepAheadBringsTheMeasuredDrop) {
  const auto pow3 = [](double t) { return 1.2 + 30 * std::pow(t, -0.6); };
  const LossCurve c = curve(pow3, 2000, 100);
  const Prediction plain = predict_final_loss(c, 6000, 100);
  const Prediction stepped = predict_final_loss(c, 6000, 100, 4800);
  EXPECT_NEAR(stepped.mid, 0.91 * pow3(full_rate(4800, 100)), 0.02 * pow3(full_rate(4800, 100)));
  EXPECT_GT(stepped.high - stepped.low, plain.high - plain.low);
  EXPECT_NEAR(stepped.band.back()[1], stepped.mid, 1e-9) << "the plot shows the drop";
  EXPECT_DOUBLE_EQ(predict_final_loss(c, 6000, 100, 1500).mid, plain.mid) << "step already seen";
  EXPECT_DOUBLE_EQ(predict_final_loss(c, 6000, 100, 6000).mid, plain.mid) << "step at the end";
  // The verdict against 1.33 (burn-in criterion 10: the curve is at 6.2 when burn-in ends):
  // without the step 1.36 is predicted, a failure; with it 0.91 x 1.39 = 1.26, whose sigma (the
  // measured drop's spread, calibrated: 0.067 here) leaves 1.33 within reach, so no longer an
  // abort; against 1.40 a success. Against 1.28 it is uncertain.
  const Verdict without = judge(c, 6000, 100, {10, 1.33});
  const Verdict with_step = judge(c, 6000, 100, {10, 1.33}, 0.95, 4800);
  EXPECT_EQ(without.verdict, "abort");
  EXPECT_EQ(with_step.verdict, "uncertain");
  EXPECT_EQ(judge(c, 6000, 100, {10, 1.40}, 0.95, 4800).verdict, "continue");
  const Verdict close = judge(c, 6000, 100, {10, 1.28}, 0.95, 4800);
  EXPECT_EQ(close.verdict, "uncertain");
  EXPECT_NEAR(close.probability, 0.6, 0.1);
  EXPECT_NE(with_step.reason.find("learning-rate step at 4800"), std::string::npos)
      << with_step.reason;
}

// The second signal: a loss that would continue, but a validation mAP still zero after burn-in.
TEST(LossCurve, AValidationMapStillZeroAtAThirdAborts) {
  const Criteria paper;
  const auto good = [](double t) { return 0.8 + 40 * std::pow(t, -0.6); };
  LossCurve c = curve(good, 2000, 1000, 0.02);
  ASSERT_EQ(judge(c, 6000, 1000, paper).verdict, "continue");
  c.validation_map = {{1000, 0.0}, {1500, 0.0004}, {2000, 0.0002}};
  Verdict v = judge(c, 6000, 1000, paper);
  EXPECT_EQ(v.verdict, "abort");
  EXPECT_DOUBLE_EQ(v.probability, 1);
  EXPECT_NE(v.reason.find("mAP"), std::string::npos) << v.reason;
  c.validation_map = {{1000, 0.0}, {2000, 0.0002}};
  EXPECT_EQ(judge(c, 6000, 1000, paper).verdict, "continue")
      << "one zero after burn-in (the one at 1000 is its end) is not enough";
  c.validation_map = {{1500, 0.0004}, {2000, 0.002}};
  EXPECT_EQ(judge(c, 6000, 1000, paper).verdict, "continue") << "it detects something";
  c.validation_map = {{1100, 0.0}, {1200, 0.0}};
  EXPECT_EQ(judge(c, 7000, 1000, paper).verdict, "continue") << "before a third of the plan";
}
