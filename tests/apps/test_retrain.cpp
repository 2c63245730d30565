// xyolo retrain and xyolo report as a user runs them (issue 15), on the project's synthetic
// scenes: one command from an export to a model folder, a report and a deploy line; errors in the
// export stop it; Ctrl-C and --resume; the report of a plain train run.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"
#include "xyolo/dataset/schema.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;

namespace {

class Retrain : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("xyolo-retrain");
    ASSERT_EQ(
        run_xyolo("synth -n 60 --seed 5 --size 160x120 --quiet -o " + dir_->str("synth")).exit_code,
        0);
    export_ = dir_->str("synth/annotations.yaml") + " --images " + dir_->str("synth/images");
    first_ = new CommandResult(run_xyolo("retrain " + export_ + " -o " + dir_->str("run") +
                                         " --iterations 20 --threads 2 --baseline " XYOLO_SOURCE_DIR
                                         "/examples/models/xyolo-paper"));
  }
  static void TearDownTestSuite() {
    delete first_;
    delete dir_;
  }
  static TempDir* dir_;
  static std::string export_;
  static CommandResult* first_;
};
TempDir* Retrain::dir_ = nullptr;
std::string Retrain::export_;
CommandResult* Retrain::first_ = nullptr;

// Every picture of the report is inline and a PNG: nothing to fetch, nothing broken. (Searched
// by hand: std::regex recurses per character and overflows the stack on megabytes of base64.)
void expect_self_contained(const std::string& html) {
  int images = 0;
  for (size_t at = html.find("<img "); at != std::string::npos; at = html.find("<img ", at + 1)) {
    ++images;
    const size_t src = html.find("src=\"", at);
    ASSERT_NE(src, std::string::npos);
    const std::string png = "data:image/png;base64,iVBORw0KGgo";
    EXPECT_EQ(html.compare(src + 5, png.size(), png), 0) << html.substr(at, 80);
  }
  EXPECT_GE(images, 4) << "statistics, training chart, PR curves, detections";
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

// What headless Chromium makes of a report: how many images it holds, how many did not load
// (read through a harness page that frames the report; the report itself has no script), and
// the console messages of Chromium's log.
struct BrowserView {
  int images = -1, broken = -1;
  std::vector<std::string> console;
};

std::string chromium() {
  for (const char* name : {"chromium", "chromium-browser"})
    if (run_shell(std::string("command -v ") + name + " > /dev/null").exit_code == 0) return name;
  return "";
}

BrowserView open_in_chromium(const fs::path& report) {
  const fs::path harness = report.parent_path() / (report.stem().string() + "-harness.html");
  write_text(harness,
             "<!DOCTYPE html><html><head><title>pending</title></head><body>\n"
             "<iframe id=\"f\" src=\"" +
                 report.filename().string() +
                 "\" width=\"1280\" height=\"800\"></iframe>\n"
                 "<script>document.getElementById('f').onload = function () {\n"
                 "  var images = this.contentDocument.images, broken = 0;\n"
                 "  for (var i = 0; i < images.length; ++i)\n"
                 "    if (!(images[i].complete && images[i].naturalWidth > 0)) ++broken;\n"
                 "  document.title = 'images=' + images.length + ' broken=' + broken;\n"
                 "};</script></body></html>\n");
  const CommandResult r = run_shell(
      "timeout 120 " + chromium() +
      " --headless=new --no-sandbox --disable-gpu "
      "--allow-file-access-from-files --virtual-time-budget=10000 --enable-logging=stderr --v=0 "
      "--dump-dom 'file://" +
      harness.string() + "' 2> '" + harness.string() + ".log'");
  BrowserView view;
  std::sscanf(
      r.output.substr(r.output.find("<title>") == std::string::npos ? 0 : r.output.find("<title>"))
          .c_str(),
      "<title>images=%d broken=%d", &view.images, &view.broken);
  std::istringstream log(read_text(harness.string() + ".log"));
  for (std::string line; std::getline(log, line);)
    if (line.find(":CONSOLE") != std::string::npos) view.console.push_back(line);
  return view;
}

// The report's test table: its figures without the timings.
std::string test_results(const fs::path& report) {
  const std::string html = read_text(report);
  const size_t from = html.find("<h2>Test results</h2>");
  return html.substr(from, html.find("<h3>Precision and recall</h3>") - from);
}

}  // namespace

// The report opens in a browser as a team opens it: it renders, every image loads, the console
// is silent and a screenshot is not blank; the same check fails on a report with a broken image.
TEST_F(Retrain, TheReportRendersInHeadlessChromium) {
  ASSERT_EQ(first_->exit_code, 0) << first_->output;
  if (chromium().empty()) GTEST_SKIP() << "chromium is absent (scripts/setup.sh installs it)";
  const fs::path copy = dir_->path() / "browser";
  fs::create_directories(copy);
  fs::copy_file(dir_->path() / "run/report.html", copy / "report.html");
  const BrowserView view = open_in_chromium(copy / "report.html");
  EXPECT_GE(view.images, 4);
  EXPECT_EQ(view.broken, 0);
  EXPECT_TRUE(view.console.empty()) << view.console.front();
  const CommandResult shot =
      run_shell("cd '" + copy.string() + "' && timeout 120 " + chromium() +
                " --headless=new --no-sandbox "
                "--disable-gpu --window-size=1280,2400 --screenshot=shot.png 'file://" +
                (copy / "report.html").string() + "' > /dev/null 2>&1");
  const cv::Mat screenshot = cv::imread((copy / "shot.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(screenshot.empty()) << shot.output;
  cv::Scalar mean, deviation;
  cv::meanStdDev(screenshot, mean, deviation);
  EXPECT_GT(deviation[0], 20) << "a blank page would be one colour";
  // The check itself: one picture's data broken.
  std::string html = read_text(copy / "report.html");
  const size_t data = html.find("base64,") + 7;
  html.replace(data, 200, "AAAA");
  write_text(copy / "broken.html", html);
  const BrowserView broken = open_in_chromium(copy / "broken.html");
  EXPECT_EQ(broken.broken, 1) << "the harness must see a broken image";
}

TEST_F(Retrain, OneCommandGivesAModelAReportAndADeployLine) {
  ASSERT_EQ(first_->exit_code, 0) << first_->output;
  for (const char* stage :
       {"[1/5] convert", "[2/5] train", "[3/5] score", "[4/5] export", "[5/5] report"})
    EXPECT_NE(first_->output.find(stage), std::string::npos) << stage << "\n" << first_->output;
  EXPECT_TRUE(fs::exists(dir_->path() / "run/model/model.json"));
  EXPECT_TRUE(fs::exists(dir_->path() / "run/model/model.weights"));
  const std::string html = read_text(dir_->path() / "run/report.html");
  expect_self_contained(html);
  for (const char* section :
       {"<h2>Dataset</h2>", "<h2>Augmentation</h2>", "<h2>Training</h2>", "<h2>Test results</h2>",
        "<h2>Model</h2>", "<h2>Reproduce</h2>", "robot FPS"})
    EXPECT_NE(html.find(section), std::string::npos) << section;
  // The deploy line compares with the baseline, in the report and as the command's last line.
  const size_t at = first_->output.find("deploy the ");
  ASSERT_NE(at, std::string::npos) << first_->output;
  const std::string line = first_->output.substr(at, first_->output.find('\n', at) - at);
  EXPECT_NE(line.find(" against "), std::string::npos) << line;
  EXPECT_NE(line.find("baseline xyolo-paper"), std::string::npos) << line;
  EXPECT_NE(html.find(line), std::string::npos) << "the report says it too";
  // The verdict is judged against the base's reference fine-tune, and the train line says so.
  EXPECT_NE(first_->output.find("verdict criteria 1.1 x the known-good run"), std::string::npos)
      << first_->output;
  EXPECT_NE(first_->output.find("xyolo-float/reference-fine-tune/loss.csv (burn-in 200)"),
            std::string::npos)
      << first_->output;
  // 20 iterations end within burn-in: no verdict yet, and the report says why.
  EXPECT_FALSE(fs::exists(dir_->path() / "run/train/verdict.json"));
  EXPECT_NE(html.find("None: the run ended within its burn-in"), std::string::npos);
}

TEST_F(Retrain, TheReportsFiguresAreEvals) {
  ASSERT_EQ(first_->exit_code, 0) << first_->output;
  const CommandResult eval = run_xyolo("eval " + dir_->str("run/model") + " " +
                                       dir_->str("run/dataset") + " --json --quiet");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const nlohmann::json e = nlohmann::json::parse(eval.output);
  char map[32];
  std::snprintf(map, sizeof map, "<b>%.1f%%</b>", 100 * e["map50"].get<double>());
  EXPECT_NE(read_text(dir_->path() / "run/report.html").find(map), std::string::npos) << map;
}

TEST_F(Retrain, ReportRebuildsTheReport) {
  ASSERT_EQ(first_->exit_code, 0) << first_->output;
  const std::string before = read_text(dir_->path() / "run/report.html");
  fs::remove(dir_->path() / "run/report.html");
  const CommandResult again = run_xyolo("report " + dir_->str("run") + " --quiet");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const std::string after = read_text(dir_->path() / "run/report.html");
  expect_self_contained(after);
  const auto deploy = [](const std::string& html) {
    const size_t at = html.find("<p class=\"deploy\">");
    return html.substr(at, html.find("</p>", at) - at);
  };
  EXPECT_EQ(deploy(after), deploy(before));
  // A plain train run has a report too.
  const CommandResult train_report = run_xyolo("report " + dir_->str("run/train") + " --quiet");
  ASSERT_EQ(train_report.exit_code, 0) << train_report.output;
  expect_self_contained(read_text(dir_->path() / "run/train/report.html"));
}

TEST_F(Retrain, ErrorsInTheExportStopTheRunBeforeTraining) {
  write_text(dir_->path() / "bad.txt", "a.png|ball|{\"x1\": 1, \"y1\": 2, \"x2\": 5}|\n");
  const CommandResult bad = run_xyolo("retrain " + dir_->str("bad.txt") + " --images " +
                                      dir_->str("synth/images") + " -o " + dir_->str("bad-run"));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find(dir_->str("bad.txt") + ":1"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "bad-run/train"));
  const CommandResult size =
      run_xyolo("retrain " + export_ + " -o " + dir_->str("bad-size") + " --size 128x");
  EXPECT_EQ(size.exit_code, 1) << size.output;
  EXPECT_NE(size.output.find("--size 128x: expected WIDTHxHEIGHT"), std::string::npos)
      << size.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "bad-size"));
  fs::create_directories(dir_->path() / "broken-record");
  write_text(dir_->path() / "broken-record/retrain.json",
             R"({"version": 1, "options": {"exports": []}, "stages": {}})");
  const CommandResult broken = run_xyolo("retrain --resume -o " + dir_->str("broken-record"));
  EXPECT_EQ(broken.exit_code, 1) << broken.output;
  EXPECT_NE(
      broken.output.find(dir_->str("broken-record/retrain.json") + ": not a retrain run record"),
      std::string::npos)
      << broken.output;
  const CommandResult exists = run_xyolo("retrain " + export_ + " -o " + dir_->str("run"));
  EXPECT_EQ(exists.exit_code, 1);
  EXPECT_NE(exists.output.find("--resume"), std::string::npos) << exists.output;
}

// Ctrl-C during training leaves a run that --resume finishes, with only -o given (and the
// network's input that --size chose).
TEST_F(Retrain, CtrlCThenResumeFinishesTheRun) {
  const std::string run = dir_->str("interrupted");
  // Ctrl-C once training has logged 5 iterations (a fixed delay would race a fast machine).
  const CommandResult stopped =
      run_shell("'" XYOLO_BINARY "' retrain " + export_ + " -o " + run +
                " --iterations 40 --size 128x96 --threads 2 > " + run +
                ".log 2>&1 & pid=$!; "
                "for i in $(seq 600); do [ \"$(wc -l < " +
                run +
                "/train/loss.csv 2>/dev/null || echo 0)\" -gt 5 ] && break; "
                "sleep 0.1; done; kill -INT $pid; wait $pid; code=$?; cat " +
                run + ".log; exit $code");
  ASSERT_EQ(stopped.exit_code, 130) << stopped.output;
  EXPECT_NE(stopped.output.find("resume with: xyolo retrain --resume -o " + run), std::string::npos)
      << stopped.output;
  EXPECT_FALSE(fs::exists(fs::path(run) / "report.html"));
  const CommandResult resumed = run_xyolo("retrain --resume -o " + run + " --threads 2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("continue the interrupted training"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(resumed.output.find("[1/5] convert"), std::string::npos) << "the conversion was done";
  EXPECT_TRUE(fs::exists(fs::path(run) / "report.html"));
  const nlohmann::json record = nlohmann::json::parse(read_text(fs::path(run) / "retrain.json"));
  EXPECT_EQ(record["options"]["iterations"], 40);
  EXPECT_TRUE(xyolo::dataset::validate_against_schema(record, "retrain.schema.json").empty())
      << record.dump(2);
  const std::string cfg = read_text(fs::path(run) / "train/train.cfg");
  EXPECT_NE(cfg.find("width=128"), std::string::npos);
  EXPECT_NE(cfg.find("height=96"), std::string::npos);
  EXPECT_NE(read_text(fs::path(run) / "report.html").find("--size 128x96"), std::string::npos)
      << "the report's command reproduces it";
}

// kill -9 during training, then --resume: with a fixed iteration count the report's figures are an
// uninterrupted run's.
TEST_F(Retrain, Kill9InTrainingThenResumeGivesTheUninterruptedReport) {
  const std::string whole = dir_->str("whole"), killed = dir_->str("killed");
  ASSERT_EQ(
      run_xyolo("retrain " + export_ + " -o " + whole + " --iterations 24 --threads 2").exit_code,
      0);
  run_shell("'" XYOLO_BINARY "' retrain " + export_ + " -o " + killed +
            " --iterations 24 --threads 2 > /dev/null 2>&1 & pid=$!; "
            "for i in $(seq 600); do [ \"$(wc -l < " +
            killed +
            "/train/loss.csv 2>/dev/null || echo 0)\" -gt 5 ] && break; "
            "sleep 0.1; done; kill -9 $pid; wait $pid");
  ASSERT_FALSE(fs::exists(fs::path(killed) / "report.html")) << "killed before the end";
  const CommandResult resumed = run_xyolo("retrain --resume -o " + killed + " --threads 2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(test_results(fs::path(killed) / "report.html"),
            test_results(fs::path(whole) / "report.html"));
  EXPECT_EQ(read_text(fs::path(killed) / "model/model.weights"),
            read_text(fs::path(whole) / "model/model.weights"))
      << "the exported model too, byte for byte";
  const auto dataset_section = [](const fs::path& report) {
    const std::string html = read_text(report);
    const size_t from = html.find("<h2>Dataset</h2>");
    return html.substr(from, html.find("<img", from) - from);
  };
  EXPECT_EQ(dataset_section(fs::path(killed) / "report.html"),
            dataset_section(fs::path(whole) / "report.html"));
}

// What a kill at the other stages leaves: no dataset (the conversion is built beside and renamed),
// or a trained run without its score, export and report. --resume completes both,
// with the uninterrupted run's test results.
TEST_F(Retrain, ResumeCompletesTheLeftoversOfEachStage) {
  ASSERT_EQ(first_->exit_code, 0) << first_->output;
  const fs::path original = dir_->path() / "run";
  const auto leave = [&](const std::string& name, const std::vector<std::string>& stages_kept,
                         const std::vector<std::string>& removed) {
    const fs::path copy = dir_->path() / name;
    fs::copy(original, copy, fs::copy_options::recursive);
    nlohmann::json record = nlohmann::json::parse(read_text(copy / "retrain.json"));
    nlohmann::json stages = nlohmann::json::object();
    for (const std::string& s : stages_kept) stages[s] = record["stages"][s];
    record["stages"] = stages;
    write_text(copy / "retrain.json", record.dump(2));
    for (const std::string& r : removed) fs::remove_all(copy / r);
    return copy;
  };
  const fs::path after_training =
      leave("after-training", {"convert", "train"}, {"model", "report.html"});
  const CommandResult finished =
      run_xyolo("retrain --resume -o " + after_training.string() + " --quiet");
  ASSERT_EQ(finished.exit_code, 0) << finished.output;
  EXPECT_EQ(test_results(after_training / "report.html"), test_results(original / "report.html"));
  EXPECT_TRUE(fs::exists(after_training / "model/model.json"));
  const fs::path in_convert = leave("in-convert", {}, {"train", "model", "report.html", "dataset"});
  const CommandResult again = run_xyolo("retrain --resume -o " + in_convert.string() + " --quiet");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(test_results(in_convert / "report.html"), test_results(original / "report.html"));
}
