// xyolo init-cfg, anchors and train as a user runs them: a cfg for the dataset, a short run whose
// model folder `xyolo eval` reads, Ctrl-C, bad options. Data: the project's synthetic scenes.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

namespace {

class TrainCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("xyolo-train-command");
    ASSERT_EQ(run_xyolo("synth -n 40 --seed 4 --quiet -o " + dir_->str("synth")).exit_code, 0);
    const CommandResult convert = run_xyolo("convert " + dir_->str("synth/annotations.yaml") +
                                            " --images " + dir_->str("synth/images") + " -o " +
                                            dir_->str("data") + " --resize 128x128 --quiet");
    ASSERT_EQ(convert.exit_code, 0) << convert.output;
    const CommandResult init =
        run_xyolo("init-cfg " + dir_->str("data") + " --size 128x128 -o " + dir_->str("x.cfg"));
    ASSERT_EQ(init.exit_code, 0) << init.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
};
TempDir* TrainCommand::dir_ = nullptr;

}  // namespace

TEST_F(TrainCommand, AnchorsAndInitCfg) {
  const CommandResult anchors = run_xyolo("anchors " + dir_->str("data") + " -n 6 --size 128x128");
  EXPECT_EQ(anchors.exit_code, 0) << anchors.output;
  EXPECT_NE(anchors.output.find("anchors = "), std::string::npos) << anchors.output;
  EXPECT_NE(anchors.output.find("average IoU = "), std::string::npos) << anchors.output;
  const std::string cfg = read_text(dir_->path() / "x.cfg");
  EXPECT_NE(cfg.find("width=128"), std::string::npos);
  EXPECT_NE(cfg.find("classes=2"), std::string::npos);
  EXPECT_NE(cfg.find("iou_loss=ciou"), std::string::npos) << "the default member's recipe";
  const CommandResult bad = run_xyolo("anchors " + dir_->str("data") + " --size 128");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("WIDTHxHEIGHT"), std::string::npos) << bad.output;
}

// --size overrides the member's input; with --cfg (which has its own) or in a bad form it is one
// error line.
TEST_F(TrainCommand, SizeSetsTheMembersInput) {
  const std::string models = "XYOLO_MODELS='" + dir_->str("no-models") + "' ";
  const CommandResult sized =
      run_shell(models + "'" XYOLO_BINARY "' train " + dir_->str("data") + " -o " +
                dir_->str("sized") + " --size 96x64 --iterations 1 --threads 1 2>&1");
  ASSERT_EQ(sized.exit_code, 0) << sized.output;
  EXPECT_NE(sized.output.find("train: xyolo-float at 96x64"), std::string::npos) << sized.output;
  EXPECT_NE(read_text(dir_->path() / "sized/train.cfg").find("width=96\nheight=64"),
            std::string::npos);
  const CommandResult both = run_xyolo("train " + dir_->str("data") + " -o " + dir_->str("both") +
                                       " --size 96x64 --cfg " + dir_->str("x.cfg"));
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.output.find("give --cfg or --size, not both"), std::string::npos) << both.output;
  const CommandResult bad =
      run_xyolo("train " + dir_->str("data") + " -o " + dir_->str("bad") + " --size 0x64");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--size 0x64: expected WIDTHxHEIGHT"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "bad/run.json")) << "nothing written for a bad option";
}

TEST_F(TrainCommand, AShortRunGivesAModelEvalReads) {
  const CommandResult train =
      run_xyolo("train " + dir_->str("data") + " --cfg " + dir_->str("x.cfg") + " -o " +
                dir_->str("run") + " --iterations 4 --eval-every 2it --quiet");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("finished after 4 of 4 iterations"), std::string::npos)
      << train.output;
  if (!std::getenv("GOMP_SPINCOUNT") && !std::getenv("OMP_WAIT_POLICY")) {
    const nlohmann::json run = nlohmann::json::parse(read_text(dir_->path() / "run/run.json"));
    EXPECT_EQ(run["openmp_wait"], "GOMP_SPINCOUNT=2000")
        << "xyolo train restarts itself with a short OpenMP spin";
  }
  const CommandResult eval = run_xyolo("eval " + dir_->str("run/model") + " " + dir_->str("data"));
  EXPECT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("mAP@0.5 = "), std::string::npos) << eval.output;
  const CommandResult check = run_xyolo("loss-check " + dir_->str("run/loss.csv") + " --json");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  // run.json says 4 planned iterations, all of them burn-in: the loss after 4 iterations is far
  // above the paper's 6, so the verdict is abort.
  const nlohmann::json verdict = nlohmann::json::parse(check.output);
  EXPECT_EQ(verdict["planned"], 4) << check.output;
  EXPECT_EQ(verdict["verdict"], "abort") << check.output;
  EXPECT_NE(verdict["reason"].get<std::string>().find("burn-in"), std::string::npos);
  const CommandResult again =
      run_xyolo("train " + dir_->str("data") + " --cfg " + dir_->str("x.cfg") + " -o " +
                dir_->str("run") + " --iterations 4 --quiet");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
}

TEST_F(TrainCommand, CtrlCSavesAndExitsCleanly) {
  const CommandResult r = run_shell("timeout --preserve-status -s INT 5 '" XYOLO_BINARY "' train " +
                                    dir_->str("data") + " --cfg " + dir_->str("x.cfg") + " -o " +
                                    dir_->str("stopped") + " --iterations 1000000 --quiet 2>&1");
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("xyolo train --resume -o"), std::string::npos) << r.output;
  for (const char* file : {"checkpoint.bin", "last.weights", "model/model.json", "loss.csv"})
    EXPECT_TRUE(fs::exists(dir_->path() / "stopped" / file)) << file;
  EXPECT_FALSE(fs::exists(dir_->path() / "stopped" / "model.tmp"));
}

TEST_F(TrainCommand, BadOptionsNameThemselves) {
  const CommandResult budget =
      run_xyolo("train " + dir_->str("data") + " -o " + dir_->str("bad") + " --budget 45x");
  EXPECT_EQ(budget.exit_code, 1);
  EXPECT_NE(budget.output.find("--budget 45x"), std::string::npos) << budget.output;
  const CommandResult both = run_xyolo("train " + dir_->str("data") + " -o " + dir_->str("bad") +
                                       " --budget 1m --iterations 5");
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.output.find("not both"), std::string::npos) << both.output;
  const CommandResult resume = run_xyolo("train --resume -o " + dir_->str("nothing-here"));
  EXPECT_EQ(resume.exit_code, 1);
  EXPECT_NE(resume.output.find("run.json"), std::string::npos) << resume.output;
}

// A second `xyolo train` on a folder in use refuses, naming the holder; after kill -9 the lock is
// gone with the process and --resume continues the run.
TEST_F(TrainCommand, OneRunPerFolderAndNoStaleLockAfterKill9) {
  const std::string run = dir_->str("locked");
  const CommandResult started = run_shell("'" XYOLO_BINARY "' train " + dir_->str("data") +
                                          " --cfg " + dir_->str("x.cfg") + " -o " + run +
                                          " --iterations 1000000 --checkpoint-every 1it --quiet "
                                          "> /dev/null 2>&1 & echo $!");
  const std::string pid = started.output.substr(0, started.output.find('\n'));
  for (int tries = 0; tries < 300 && !fs::exists(fs::path(run) / "checkpoint.bin"); ++tries)
    run_shell("sleep 0.1");
  ASSERT_TRUE(fs::exists(fs::path(run) / "checkpoint.bin")) << "the first run never checkpointed";
  const CommandResult second =
      run_shell("timeout -s KILL 30 '" XYOLO_BINARY "' train --resume -o " + run + " --quiet 2>&1");
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_NE(second.output.find("another xyolo train (pid " + pid + ") is using this run folder"),
            std::string::npos)
      << second.output;
  run_shell("kill -9 " + pid + "; while kill -0 " + pid + " 2>/dev/null; do sleep 0.05; done");
  const CommandResult resumed =
      run_shell("timeout --preserve-status -s INT 3 '" XYOLO_BINARY "' train --resume -o " + run +
                " --quiet 2>&1");
  EXPECT_EQ(resumed.exit_code, 130)
      << "the resumed run should train until Ctrl-C: " << resumed.output;
  EXPECT_EQ(resumed.output.find("another xyolo train"), std::string::npos) << resumed.output;
}

// Without --cfg, `xyolo train` trains the family's default member with the default recipe and
// starts from the member's shipped base (XYOLO_MODELS/NAME); --from-scratch opts out, and a missing
// base is said, not silent.
TEST_F(TrainCommand, TheDefaultNetworkStartsFromItsShippedBase) {
  const std::string models = dir_->str("models");
  const std::string env = "XYOLO_MODELS='" + models + "' ";
  const auto train = [&](const std::string& run, const std::string& flags) {
    return run_shell(env + "'" XYOLO_BINARY "' train " + dir_->str("data") + " -o " +
                     dir_->str(run) + " --iterations 2 --threads 1 " + flags + " 2>&1");
  };
  fs::create_directories(models);
  const CommandResult none = train("no-base", "");
  ASSERT_EQ(none.exit_code, 0) << none.output;
  EXPECT_NE(none.output.find("no shipped base " + models + "/xyolo-float"), std::string::npos)
      << none.output;
  const nlohmann::json first = nlohmann::json::parse(read_text(dir_->path() / "no-base/run.json"));
  // The scenes were converted at 128x128: the default member trains at their size, not above.
  EXPECT_EQ(first["cfg_source"], "built in: xyolo-float for 2 classes at 128x128");
  EXPECT_NE(read_text(dir_->path() / "no-base/train.cfg").find("width=128\nheight=128"),
            std::string::npos);
  EXPECT_EQ(first["augment"], "light");
  EXPECT_EQ(first["init_from"], "");
  EXPECT_EQ(read_text(dir_->path() / "no-base/train.cfg").find("xnor=1"), std::string::npos);

  fs::copy(dir_->path() / "no-base/model", fs::path(models) / "xyolo-float");
  const CommandResult based = train("from-base", "");
  ASSERT_EQ(based.exit_code, 0) << based.output;
  EXPECT_NE(based.output.find("xyolo-float, starting from its shipped base"), std::string::npos)
      << based.output;
  const nlohmann::json run = nlohmann::json::parse(read_text(dir_->path() / "from-base/run.json"));
  EXPECT_EQ(run["init_from"], models + "/xyolo-float/model.weights");

  const CommandResult scratch = train("scratch", "--from-scratch");
  ASSERT_EQ(scratch.exit_code, 0) << scratch.output;
  EXPECT_EQ(scratch.output.find("shipped base"), std::string::npos) << scratch.output;
  EXPECT_EQ(nlohmann::json::parse(read_text(dir_->path() / "scratch/run.json"))["init_from"], "");

  const CommandResult paper = train("paper", "--network xyolo-paper --from-scratch");
  ASSERT_EQ(paper.exit_code, 0) << paper.output;
  EXPECT_NE(read_text(dir_->path() / "paper/train.cfg").find("xnor=1"), std::string::npos);
  const CommandResult unknown = train("unknown", "--network xyolo-huge");
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("no network xyolo-huge in the family (xyolo-paper, xyolo-float"),
            std::string::npos)
      << unknown.output;
  const CommandResult both = train("both", "--from-scratch --init-from " + models + "/xyolo-float");
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.output.find("not both"), std::string::npos) << both.output;
}
