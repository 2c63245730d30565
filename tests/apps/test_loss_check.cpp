// xyolo loss-check on Darknet-format logs written here: continue, abort, uncertain, bad criteria.
#include <cmath>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"
#include "xyolo/dataset/schema.h"

using namespace xyolo::testing;

namespace {

std::string darknet_log(double c, double a, int n) {
  std::ostringstream log;
  for (int t = 1; t <= n; ++t) {
    const double avg = c + a * std::pow(t, -0.6);
    log << "Region 16 Avg IOU: 0.1, Class: 0.5, Obj: 0.2\n"
        << t << ": " << avg * 1.05 << ", " << avg << " avg, 0.001000 rate, 0.2 seconds, " << 64 * t
        << " images\n";
  }
  return log.str();
}

}  // namespace

TEST(LossCheck, VerdictsOnDarknetLogs) {
  TempDir dir{"xyolo-loss-check"};
  write_text(dir.path() / "good.log", darknet_log(1.0, 40, 2000));
  write_text(dir.path() / "stuck.log", darknet_log(2.8, 10, 2000));
  write_text(dir.path() / "short.log", darknet_log(1.0, 40, 300));
  auto verdict = [&](const std::string& file, const std::string& extra = "") {
    const CommandResult r = run_xyolo("loss-check '" + dir.str(file) + "' --json" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json document = nlohmann::json::parse(r.output);
    for (const auto& problem :
         xyolo::dataset::validate_against_schema(document, "verdict.schema.json"))
      ADD_FAILURE() << file << extra << ": " << problem.message << "\n" << document.dump();
    return document;
  };
  const auto good = verdict("good.log");
  EXPECT_EQ(good["verdict"], "continue") << good.dump();
  EXPECT_EQ(good["iterations_seen"], 2000);
  EXPECT_LT(good["predicted_final_loss"][1].get<double>(), 1.5);
  nlohmann::json broken = good;
  broken["verdict"] = "maybe";
  EXPECT_FALSE(xyolo::dataset::validate_against_schema(broken, "verdict.schema.json").empty())
      << "the schema is not an empty promise";
  EXPECT_EQ(verdict("stuck.log")["verdict"], "abort");
  EXPECT_EQ(verdict("stuck.log", " --criteria burn-in=6,final=3.5")["verdict"], "continue")
      << "criteria from --criteria";
  const auto in_burn_in = verdict("short.log");
  EXPECT_EQ(in_burn_in["verdict"], "uncertain") << "no verdict during burn-in";
  EXPECT_TRUE(in_burn_in["loss_at_burn_in_end"].is_null()) << "not measured yet";
  EXPECT_TRUE(in_burn_in["predicted_final_loss"].is_null()) << "nothing predicted";
  // Past a shorter burn-in, a prediction: 300 iterations say little of iteration 6,000 (uncertain,
  // the interval 20x the spread of the curve seen), enough for 1,000 against a looser criterion.
  const auto shorter = verdict("short.log", " --burn-in 100");
  EXPECT_GT(shorter["predicted_final_loss"][1].get<double>(), 0) << shorter.dump();
  EXPECT_EQ(shorter["reason"].get<std::string>().find("burn-in"), std::string::npos)
      << shorter.dump();
  EXPECT_EQ(verdict("short.log",
                    " --burn-in 100 --planned 1000 --criteria burn-in=6,final=2.5")["verdict"],
            "continue");
  // The burn-in rule decides without a prediction; the document says which criteria it used.
  write_text(dir.path() / "high.log", darknet_log(7.0, 40, 1200));
  const auto high = verdict("high.log");
  EXPECT_EQ(high["verdict"], "abort");
  EXPECT_GT(high["loss_at_burn_in_end"].get<double>(), 7.0);
  EXPECT_TRUE(high["predicted_final_loss"].is_null()) << high.dump();
  EXPECT_EQ(high["criteria"]["source"], "the paper's");
  const CommandResult said = run_xyolo("loss-check '" + dir.str("high.log") + "'");
  EXPECT_NE(said.output.find("criteria (the paper's): burn-in < 6, final < 1.5"), std::string::npos)
      << "the plain report names the criteria with a rule's verdict too:\n"
      << said.output;
  EXPECT_EQ(verdict("stuck.log", " --criteria burn-in=6,final=3.5")["criteria"]["source"],
            "--criteria");
  const CommandResult bad = run_xyolo("loss-check '" + dir.str("good.log") + "' --criteria final");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("expected burn-in=L1,final=L2"), std::string::npos) << bad.output;
  const CommandResult plotted =
      run_xyolo("loss-check '" + dir.str("stuck.log") + "' --plot '" + dir.str("stuck.png") + "'");
  EXPECT_EQ(plotted.exit_code, 0) << plotted.output;
  EXPECT_GT(std::filesystem::file_size(dir.path() / "stuck.png"), 5000u);
  write_text(dir.path() / "empty.log", "nothing\n");
  EXPECT_EQ(run_xyolo("loss-check '" + dir.str("empty.log") + "'").exit_code, 1);
}
