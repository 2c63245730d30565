// xyolo sweep as a user runs it (issue 18), on the project's synthetic scenes with fixed iteration
// budgets (so that every number but the timings repeats): a tiny sweep to its winner and report,
// a sweep killed with -9 and resumed, and the same sweep through a single-node Slurm started here.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

namespace {

// 4 trials, rungs at 8 and 16 of 24 iterations, half kept: 4, 2, then 1 trial.
const char* const kSpace =
    "iterations: 24\n"
    "rungs: 3\n"
    "keep: 0.5\n"
    "parameters:\n"
    "  input: [128x128, 160x128]\n"
    "  learning_rate: [0.001, 0.01]\n";

class Sweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("xyolo-sweep");
    data_ = synthetic_dataset(*dir_, 60, 7);
    write_text(dir_->path() / "space.yaml", kSpace);
    straight_ = new CommandResult(run_xyolo(command("straight")));
  }
  static void TearDownTestSuite() {
    delete straight_;
    delete dir_;
  }
  // Two trials at once, one thread each: the local and Slurm runs must use the same counts.
  static std::string command(const std::string& out, const std::string& more = "") {
    return "sweep " + data_ + " --space " + dir_->str("space.yaml") + " -o " + dir_->str(out) +
           " --parallel 2 --threads 1 " + more;
  }
  static TempDir* dir_;
  static std::string data_;
  static CommandResult* straight_;
};
TempDir* Sweep::dir_ = nullptr;
std::string Sweep::data_;
CommandResult* Sweep::straight_ = nullptr;

// leaderboard.csv without the columns that are timings (train_seconds, latency_ms, and the Pareto
// flag that follows from latency).
std::vector<std::string> repeatable_rows(const fs::path& csv) {
  std::vector<std::string> rows;
  std::istringstream in(read_text(csv));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string v; std::getline(fields, v, ',');) f.push_back(v);
    if (f.size() < 14) continue;
    std::string kept;
    for (size_t k = 0; k < f.size(); ++k)
      if (k != f.size() - 4 && k != f.size() - 3 && k != f.size() - 1) kept += f[k] + ",";
    rows.push_back(kept);
  }
  return rows;
}

int count_statuses(const fs::path& jobs) {
  int n = 0;
  if (!fs::exists(jobs)) return 0;
  for (const auto& e : fs::directory_iterator(jobs)) n += e.path().extension() == ".status";
  return n;
}

}  // namespace

TEST_F(Sweep, ATinySweepRunsToAWinnerWithItsReport) {
  ASSERT_EQ(straight_->exit_code, 0) << straight_->output;
  const fs::path out = dir_->path() / "straight";
  EXPECT_NE(straight_->output.find("winner trial "), std::string::npos) << straight_->output;
  EXPECT_NE(straight_->output.find("ETA"), std::string::npos) << "progress with an ETA";
  const std::vector<std::string> rows = repeatable_rows(out / "leaderboard.csv");
  ASSERT_EQ(rows.size(), 5u) << "a header and 4 trials";
  const nlohmann::json state = nlohmann::json::parse(read_text(out / "sweep.json"));
  EXPECT_TRUE(xyolo::dataset::validate_against_schema(state, "sweep.schema.json").empty());
  ASSERT_EQ(state["rungs"].size(), 3u);
  EXPECT_EQ(state["rungs"][0]["trials"].size(), 4u);
  EXPECT_EQ(state["rungs"][1]["trials"].size(), 2u) << "half kept";
  EXPECT_EQ(state["rungs"][2]["trials"].size(), 1u);
  EXPECT_EQ(state["rungs"][0]["stop_at"], "8it");
  // The winner is a model folder, the finished trial's own.
  EXPECT_EQ(state["winner"], state["rungs"][2]["trials"][0]);
  const std::string finalist = std::to_string(state["rungs"][2]["trials"][0].get<int>());
  const fs::path trial = out / "trials" / (std::string(3 - finalist.size(), '0') + finalist);
  EXPECT_EQ(read_text(out / "winner/model.weights"), read_text(trial / "model/model.weights"));
  EXPECT_TRUE(fs::exists(out / "winner/model.json"));
  const nlohmann::json model = nlohmann::json::parse(read_text(out / "winner/model.json"));
  EXPECT_EQ(model["training"]["iterations"], 24) << "the winner ran the whole budget";
  // Paused trials were planned for the whole budget: their plan says 24, not 8.
  const nlohmann::json run = nlohmann::json::parse(read_text(out / "trials/000/run.json"));
  EXPECT_EQ(run["planned_iterations"], 24);
  // 4 x 8 + 2 x 8 + 1 x 8 = 56 of 96 iterations.
  const std::string html = read_text(out / "report.html");
  EXPECT_NE(html.find("56 it"), std::string::npos);
  EXPECT_NE(html.find("41.7%"), std::string::npos) << "the compute saved";
  for (const char* part : {"<h2>Leaderboard</h2>", "<h2>Loss curves</h2>", "Pareto"})
    EXPECT_NE(html.find(part), std::string::npos) << part;
  EXPECT_EQ(html.find("http"), std::string::npos) << "self-contained";
  int images = 0;
  for (size_t at = html.find("src=\"data:image/png;base64,iVBORw0KGgo"); at != std::string::npos;
       at = html.find("src=\"data:image/png;base64,iVBORw0KGgo", at + 1))
    ++images;
  EXPECT_EQ(images, 3) << "loss curves, mAP against latency, mAP against size";
}

TEST_F(Sweep, ASweepKilledMidwayResumesToTheSameLeaderboard) {
  ASSERT_EQ(straight_->exit_code, 0) << straight_->output;
  const fs::path out = dir_->path() / "killed";
  // setsid: the sweep and its trials in one process group, killed together as a power cut would.
  const CommandResult started = run_shell("setsid " XYOLO_BINARY " " + command("killed") + " > " +
                                          dir_->str("killed.log") + " 2>&1 & echo $!");
  const int pid = std::atoi(started.output.c_str());
  ASSERT_GT(pid, 0) << started.output;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (count_statuses(out / "jobs/rung-1") < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(::kill(-pid, SIGKILL), 0)
      << "the sweep ended before the kill: " << read_text(dir_->path() / "killed.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int done_before = count_statuses(out / "jobs/rung-0");
  EXPECT_EQ(done_before, 4) << "rung 0 was done";
  EXPECT_NE(read_text(out / "report.html").find("rung 1 of 3 done"), std::string::npos)
      << "the report as it stood after the first rung";
  const CommandResult resumed = run_xyolo("sweep --resume -o " + out.string() + " --threads 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(resumed.output.find("rung 1/3: trial"), std::string::npos)
      << "no trial of the finished rung ran again:\n"
      << resumed.output;
  EXPECT_EQ(repeatable_rows(out / "leaderboard.csv"),
            repeatable_rows(dir_->path() / "straight/leaderboard.csv"));
}

// A single-node Slurm on localhost (no munge: auth/none; no cgroups: proctrack/linuxproc), started
// for this test and stopped after it. The same sweep through --executor slurm gives the local
// executor's leaderboard.
TEST_F(Sweep, ThroughSlurmTheLeaderboardEqualsTheLocalOne) {
  if (run_shell("command -v slurmctld && command -v slurmd && command -v sbatch").exit_code != 0)
    GTEST_SKIP() << "slurm-wlm is not installed (scripts/setup.sh installs it): test skipped";
  ASSERT_EQ(straight_->exit_code, 0) << straight_->output;
  const TempDir slurm("xyolo-slurm");
  const std::string host = run_shell("hostname -s").output;
  const std::string node = host.substr(0, host.find_first_of("\r\n"));
  std::mt19937 rng(std::random_device{}());
  const int port = 20000 + int(rng() % 20000);
  const std::string s = slurm.str();
  write_text(slurm.path() / "slurm.conf",
             "ClusterName=xyolotest\nSlurmctldHost=" + node +
                 "\nSlurmUser=root\nSlurmdUser=root\nAuthType=auth/none\nCredType=cred/none\n"
                 "SlurmctldPort=" +
                 std::to_string(port) + "\nSlurmdPort=" + std::to_string(port + 1) +
                 "\nStateSaveLocation=" + s + "/state\nSlurmdSpoolDir=" + s +
                 "/spool\nSlurmctldPidFile=" + s + "/slurmctld.pid\nSlurmdPidFile=" + s +
                 "/slurmd.pid\nSlurmctldLogFile=" + s + "/slurmctld.log\nSlurmdLogFile=" + s +
                 "/slurmd.log\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
                 "JobAcctGatherType=jobacct_gather/none\nSelectType=select/cons_tres\n"
                 "SelectTypeParameters=CR_CPU\nMpiDefault=none\nReturnToService=2\n"
                 "SchedulerType=sched/builtin\nNodeName=" +
                 node +
                 " CPUs=2 State=UNKNOWN\nPartitionName=test Nodes=ALL Default=YES "
                 "MaxTime=INFINITE State=UP\n");
  fs::create_directories(slurm.path() / "state");
  fs::create_directories(slurm.path() / "spool");
  const std::string env = "SLURM_CONF=" + s + "/slurm.conf ";
  struct Daemons {  // stopped however the test ends
    std::string env;
    ~Daemons() { run_shell(env + "scontrol shutdown > /dev/null 2>&1"); }
  } daemons{env};
  ASSERT_EQ(run_shell(env + "slurmctld -c && " + env + "slurmd").exit_code, 0);
  bool idle = false;
  for (int k = 0; k < 100 && !idle; ++k) {
    idle = run_shell(env + "sinfo -h -o %t").output.find("idle") != std::string::npos;
    if (!idle) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(idle) << read_text(slurm.path() / "slurmctld.log");
  const CommandResult swept =
      run_shell(env + XYOLO_BINARY " " + command("slurm", "--executor slurm"));
  ASSERT_EQ(swept.exit_code, 0) << swept.output << read_text(slurm.path() / "slurmctld.log");
  EXPECT_NE(swept.output.find("submitted to Slurm"), std::string::npos) << swept.output;
  EXPECT_TRUE(fs::exists(dir_->path() / "slurm/jobs/rung-0/array.sh"));
  EXPECT_EQ(repeatable_rows(dir_->path() / "slurm/leaderboard.csv"),
            repeatable_rows(dir_->path() / "straight/leaderboard.csv"));
}

// A parameter the network's cfg cannot take is one error line at its line of the space file, and
// the sweep folder is not created.
TEST_F(Sweep, ABadParameterIsOneLineAndLeavesNoFolder) {
  write_text(dir_->path() / "bad.yaml",
             "iterations: 12\nparameters:\n  learning_rate: [0.01]\n  convolutional.40.filters: "
             "[8]\n");
  const CommandResult r = run_xyolo("sweep " + data_ + " --space " + dir_->str("bad.yaml") +
                                    " -o " + dir_->str("bad-sweep"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("bad.yaml:4: parameter 'convolutional.40.filters': "), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "bad-sweep"));
}
