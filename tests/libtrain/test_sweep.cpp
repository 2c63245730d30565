// The sweep's pieces (issue 18): its space file and errors, the trials it samples, their cfgs,
// and the successive-halving and Pareto decisions. Running trials: tests/apps/test_sweep.cpp.
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "test_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/train/sweep.h"
#include "xyolo/train/xyolo_cfg.h"

using namespace xyolo::train;
using xyolo::testing::message_of;

namespace {

const char* const kSpace =
    "iterations: 30\n"
    "rungs: 3\n"
    "parameters:\n"
    "  input: [256x256, 320x256]\n"
    "  learning_rate: [0.001, 0.01, 0.1]\n"
    "  convolutional.0.filters: [2, 4]\n";

std::string error_of(const std::string& text) {
  return message_of<xyolo::dataset::InputError>([&] { parse_sweep_space(text, "space.yaml"); });
}

TrialResult result(int id, const std::string& status, double map, const std::string& verdict = "") {
  TrialResult r;
  r.id = id, r.status = status, r.validation_map = map, r.verdict = verdict;
  return r;
}

}  // namespace

TEST(SweepSpace, ReadsItsKeysAndDefaults) {
  const SweepSpace s = parse_sweep_space(kSpace, "space.yaml");
  EXPECT_EQ(s.iterations, 30);
  EXPECT_EQ(s.rungs, 3);
  EXPECT_DOUBLE_EQ(s.keep, .5);
  EXPECT_EQ(s.search, "grid");
  ASSERT_EQ(s.parameters.size(), 3u);
  EXPECT_EQ(s.parameters[1].first, "learning_rate");
  EXPECT_EQ(s.parameters[1].second, (std::vector<std::string>{"0.001", "0.01", "0.1"}));
  EXPECT_EQ(s.parameter_lines[2], 6);
  EXPECT_DOUBLE_EQ(parse_sweep_space("budget: 15m\nparameters:\n  burn_in: [200]\n", "s").budget_s,
                   900);
}

TEST(SweepSpace, EveryMistakeIsOneLineAtItsLine) {
  EXPECT_EQ(error_of("iterations: 30\nparameters:\n  input: [256x256, 300x200]\n"),
            "space.yaml:3: input '300x200': expected WxH, both multiples of 32 (e.g. 320x256)");
  EXPECT_EQ(
      error_of("iterations: 30\nrung: 3\nparameters:\n  burn_in: [1]\n"),
      "space.yaml:2: at rung: unknown key 'rung' (known keys: schemas/sweep-space.schema.json)");
  EXPECT_EQ(error_of("budget: 15m\niterations: 30\nparameters:\n  burn_in: [1]\n"),
            "space.yaml:1: give each trial's budget (e.g. budget: 15m) or iterations");
  EXPECT_EQ(error_of("budget: soon\nparameters:\n  burn_in: [1]\n"),
            "space.yaml:1: budget soon: expected a duration such as 45m, 1h30m, 90s");
  EXPECT_NE(error_of("iterations: 9\nparameters:\n  network: [xyolo-huge]\n")
                .find("space.yaml:3: network 'xyolo-huge' is not one of"),
            std::string::npos);
  EXPECT_EQ(error_of("iterations: 9\nsearch: random\nparameters:\n  burn_in: [1, 2]\n"),
            "space.yaml:2: a random search needs trials: N");
  EXPECT_EQ(error_of("iterations: 9\nparameters:\n  convolutional.x.filters: [1]\n"),
            "space.yaml:3: parameter 'convolutional.x.filters': expected network, input, augment, "
            "anchors, KEY, SECTION.KEY or SECTION.N.KEY");
  EXPECT_EQ(error_of("iterations: 9\nparameters:\n  burn_in: []\n").rfind("space.yaml:3: ", 0), 0u);
}

TEST(SweepTrials, TheGridVariesTheLastParameterFastestAndRandomDrawsAreDistinct) {
  SweepSpace s = parse_sweep_space(kSpace, "space.yaml");
  const std::vector<Trial> grid = sample_trials(s);
  ASSERT_EQ(grid.size(), 12u);
  EXPECT_EQ(grid[0].label(), "input=256x256 learning_rate=0.001 convolutional.0.filters=2");
  EXPECT_EQ(grid[1].label(), "input=256x256 learning_rate=0.001 convolutional.0.filters=4");
  EXPECT_EQ(grid[11].label(), "input=320x256 learning_rate=0.1 convolutional.0.filters=4");
  EXPECT_EQ(grid[11].id, 11);
  s.search = "random", s.trials = 5;
  const std::vector<Trial> drawn = sample_trials(s);
  ASSERT_EQ(drawn.size(), 5u);
  std::set<std::string> labels;
  for (const Trial& t : drawn) labels.insert(t.label());
  EXPECT_EQ(labels.size(), 5u) << "no trial twice";
  EXPECT_EQ(sample_trials(s)[3].label(), drawn[3].label()) << "the same seed, the same draws";
  s.trials = 40;
  EXPECT_EQ(sample_trials(s).size(), 12u) << "no more trials than combinations";
}

TEST(SweepTrials, ATrialsCfgHasItsValues) {
  const SweepSpace s = parse_sweep_space(kSpace, "space.yaml");
  const Trial t = sample_trials(s)[9];  // 320x256, 0.01, filters 4
  const TrialSetup setup = trial_setup(s, t, 3);
  EXPECT_NE(setup.cfg_text.find("width=320"), std::string::npos);
  EXPECT_NE(setup.cfg_text.find("height=256"), std::string::npos);
  EXPECT_NE(setup.cfg_text.find("learning_rate=0.01\n"), std::string::npos);
  EXPECT_NE(setup.cfg_text.find("classes=3"), std::string::npos);
  const size_t conv = setup.cfg_text.find("[convolutional]");
  EXPECT_EQ(setup.cfg_text.find("filters=", conv), setup.cfg_text.find("filters=4", conv));
  EXPECT_EQ(setup.augment, "light");
  const SweepSpace bad =
      parse_sweep_space("iterations: 9\nparameters:\n  convolutional.99.filters: [8]\n", "b.yaml");
  EXPECT_NE(message_of<xyolo::dataset::InputError>([&] {
              trial_setup(bad, sample_trials(bad)[0], 2);
            }).rfind("b.yaml:3: parameter 'convolutional.99.filters': ", 0),
            std::string::npos);
}

namespace {

// The numbers of a cfg's first "anchors = " line.
std::vector<double> anchors_of(const std::string& cfg) {
  const size_t at = cfg.find("anchors = ");
  std::istringstream line(cfg.substr(at + 10, cfg.find('\n', at) - at - 10));
  std::vector<double> numbers;
  for (std::string number; std::getline(line, number, ',');) numbers.push_back(std::stod(number));
  return numbers;
}

}  // namespace

// `anchors` is a count: each trial's anchors are k-means of the dataset's boxes at its input size,
// shared among the heads; a count the heads or the boxes cannot give is one line at the parameter.
TEST(SweepTrials, TheAnchorCountIsAParameter) {
  const SweepSpace s = parse_sweep_space(
      "iterations: 9\nparameters:\n  input: [256x256, 512x256]\n  anchors: [4, 8]\n", "a.yaml");
  std::vector<xyolo::dataset::BoxSize> boxes;  // four clusters, as fractions of the image
  for (int k = 0; k < 40; ++k) {
    const double side = .02 * (1 << (k % 4)) * (1 + .01 * (k % 7));
    boxes.push_back({side, side});
  }
  const std::vector<Trial> trials = sample_trials(s);
  ASSERT_EQ(trials.size(), 4u);
  const TrialSetup four = trial_setup(s, trials[0], 2, boxes);  // 256x256, 4 anchors
  EXPECT_EQ(anchor_count(four.cfg_text), 4);
  EXPECT_NE(four.cfg_text.find("mask = 2,3"), std::string::npos);
  EXPECT_NE(four.cfg_text.find("mask = 0,1"), std::string::npos);
  // The clusters' sides at 256 px: 5.3, 10.6, 21.2, 42.4 (the cfg holds whole pixels).
  const std::vector<double> square = anchors_of(four.cfg_text);
  ASSERT_EQ(square.size(), 8u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(square[size_t(2 * k)], 5.3 * (1 << k), .6 * (1 << k)) << k;
    EXPECT_EQ(square[size_t(2 * k)], square[size_t(2 * k + 1)]) << k;
  }
  const std::vector<double> wide = anchors_of(trial_setup(s, trials[2], 2, boxes).cfg_text);
  ASSERT_EQ(wide.size(), 8u);  // 512x256: the same boxes twice as wide
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(wide[size_t(2 * k)], 2 * square[size_t(2 * k)], 1.01);
  EXPECT_EQ(anchor_count(trial_setup(s, trials[1], 2, boxes).cfg_text), 8);
  const SweepSpace odd =
      parse_sweep_space("iterations: 9\nparameters:\n  anchors: [5]\n", "o.yaml");
  EXPECT_EQ(message_of<xyolo::dataset::InputError>(
                [&] { trial_setup(odd, sample_trials(odd)[0], 2, boxes); }),
            "o.yaml:3: parameter 'anchors': the network's 2 [yolo] heads cannot share 5 anchors: "
            "give a multiple of 2");
  EXPECT_NE(message_of<xyolo::dataset::InputError>([&] {
              parse_sweep_space("iterations: 9\nparameters:\n  anchors: [0]\n", "z.yaml");
            }).find("z.yaml:3: anchors '0': expected how many"),
            std::string::npos);
}

TEST(SweepDecisions, PromotionSkipsAbortsAndKeepsTheBestShare) {
  const std::vector<TrialResult> ran = {
      result(0, "paused", .30),          result(1, "paused", .50), result(2, "aborted", .90),
      result(3, "paused", .80, "abort"), result(4, "failed", .99), result(5, "paused", .50)};
  EXPECT_EQ(promote(ran, .5), (std::vector<int>{0, 1, 5})) << "3 of 6, never an aborted one";
  EXPECT_EQ(promote(ran, .2), (std::vector<int>{1, 5})) << "ceil(1.2): 2, the two at .50";
  EXPECT_EQ(promote(ran, .1), (std::vector<int>{1})) << "a tie goes to the lower id";
  EXPECT_EQ(promote(ran, .01), (std::vector<int>{1})) << "at least one";
  EXPECT_TRUE(promote({result(0, "aborted", .5)}, .5).empty());
}

TEST(SweepDecisions, TheParetoFrontIsWhatNothingBeats) {
  std::vector<TrialResult> r = {result(0, "finished", .5), result(1, "finished", .6),
                                result(2, "finished", .4), result(3, "finished", .7)};
  const double ms[] = {1, 2, 3, 4};
  for (size_t k = 0; k < r.size(); ++k) r[k].latency_ms = ms[k];
  mark_pareto_front(r);
  EXPECT_TRUE(r[0].pareto);
  EXPECT_TRUE(r[1].pareto);
  EXPECT_FALSE(r[2].pareto) << "slower and worse than 0 and 1";
  EXPECT_TRUE(r[3].pareto);
  r.push_back(result(4, "aborted", .9));
  r.back().latency_ms = .5;
  mark_pareto_front(r);
  EXPECT_FALSE(r[4].pareto) << "an aborted trial's mAP is of a run stopped early";
  EXPECT_TRUE(r[0].pareto) << "and it dominates no one";
}

TEST(SweepSpace, CriteriaComeFromAReferencePerNetwork) {
  xyolo::testing::TempDir dir;
  xyolo::testing::write_text(dir.path() / "ref-float/loss.csv", "iteration\n");
  xyolo::testing::write_text(dir.path() / "ref-any/loss.csv", "iteration\n");
  const std::string space =
      "iterations: 9\ncriteria_from:\n  xyolo-float: ref-float\n"
      "parameters:\n  network: [xyolo-float, xyolo-paper]\n";
  xyolo::testing::write_text(dir.path() / "s.yaml", space);
  const SweepSpace s = read_sweep_space(dir.str("s.yaml"));
  EXPECT_EQ(s.criteria_from_for("xyolo-float"), (dir.path() / "ref-float").string());
  EXPECT_EQ(s.criteria_from_for("xyolo-paper"), "") << "no reference: the paper's criteria";
  xyolo::testing::write_text(
      dir.path() / "t.yaml",
      "iterations: 9\ncriteria_from: ref-any\nparameters:\n  burn_in: [1]\n");
  EXPECT_EQ(read_sweep_space(dir.str("t.yaml")).criteria_from_for("xyolo-paper"),
            (dir.path() / "ref-any").string());
  xyolo::testing::write_text(dir.path() / "u.yaml",
                             "iterations: 9\ncriteria_from:\n  xyolo-huge: ref-any\n"
                             "parameters:\n  burn_in: [1]\n");
  EXPECT_NE(message_of<xyolo::dataset::InputError>([&] {
              read_sweep_space(dir.str("u.yaml"));
            }).find("u.yaml:3: criteria_from: 'xyolo-huge' is not a network"),
            std::string::npos);
}
