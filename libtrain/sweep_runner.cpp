// Running a sweep: each rung's trials as shell scripts (the same for both executors), run here or
// as a Slurm array job, then read back from the trials' folders, promoted, and written down.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "html.h"
#include "xyolo/dataset/darknet_dataset.h"
#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/infer/detector.h"
#include "xyolo/train/durations.h"
#include "xyolo/train/sweep.h"

extern char** environ;

namespace fs = std::filesystem;

namespace xyolo::train {

namespace {

using Clock = std::chrono::steady_clock;

std::string quoted(const std::string& text) {  // for bash: '...' with ' as '\''
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string absolute(const std::string& path) {
  return fs::absolute(path).lexically_normal().string();
}

// Where everything of a sweep lives (see sweep.h).
struct SweepPaths {
  fs::path dir;
  fs::path trial(int id) const { return dir / "trials" / trial_name(id); }
  fs::path cfg(int id) const { return dir / "cfgs" / (trial_name(id) + ".cfg"); }
  fs::path jobs(int rung) const { return dir / "jobs" / ("rung-" + std::to_string(rung)); }
  fs::path script(int rung, int id) const { return jobs(rung) / (trial_name(id) + ".sh"); }
  fs::path status(int rung, int id) const { return jobs(rung) / (trial_name(id) + ".status"); }
  fs::path log(int rung, int id) const {
    return dir / "logs" / (trial_name(id) + ".rung-" + std::to_string(rung) + ".log");
  }
};

// --stop-at of rung r: a share of the budget in iterations or seconds; "" for the last rung.
std::string stop_at(const SweepSpace& s, int rung) {
  if (rung + 1 >= s.rungs) return "";
  if (s.iterations > 0) return std::to_string(s.iterations * (rung + 1) / s.rungs) + "it";
  return std::to_string(int(std::lround(s.budget_s * (rung + 1) / s.rungs))) + "s";
}

// The bash script that takes trial `t` to rung `rung`: it starts the run, or resumes it when it
// has begun (a promotion, or a rung killed midway). Its exit code goes to the status file, which
// marks the trial's rung as done; an interrupted run (Ctrl-C, a signal) writes none.
std::string trial_script(const SweepOptions& o, const SweepSpace& s, const SweepPaths& p,
                         const Trial& t, const TrialSetup& setup, int rung) {
  std::vector<std::string> common;
  const std::string stop = stop_at(s, rung);
  if (!stop.empty()) common.insert(common.end(), {"--stop-at", stop});
  common.insert(common.end(), {"--early-abort", "--threads", std::to_string(o.threads), "--quiet"});
  if (!s.criteria.empty()) common.insert(common.end(), {"--criteria", s.criteria});
  if (const std::string reference = s.criteria_from_for(setup.network); !reference.empty())
    common.insert(common.end(), {"--criteria-from", reference});
  std::vector<std::string> start = {o.xyolo,
                                    "train",
                                    absolute(o.dataset),
                                    "-o",
                                    p.trial(t.id).string(),
                                    "--cfg",
                                    p.cfg(t.id).string(),
                                    "--seed",
                                    std::to_string(s.seed),
                                    "--augment",
                                    setup.augment};
  if (s.iterations > 0)  // evaluated at fixed iterations, a twelfth apart: the same on any machine
    start.insert(start.end(), {"--iterations", std::to_string(s.iterations), "--eval-every",
                               std::to_string(std::max(1, s.iterations / 12)) + "it"});
  else
    start.insert(start.end(), {"--budget", std::to_string(int(std::lround(s.budget_s))) + "s"});
  const fs::path base = fs::path(o.models_dir) / setup.network;
  if (!s.from_scratch && !o.models_dir.empty() && fs::exists(base / "model.json"))
    start.insert(start.end(), {"--init-from", base.string()});
  std::vector<std::string> resume = {o.xyolo, "train", "--resume", "-o", p.trial(t.id).string()};
  const auto line = [](std::vector<std::string> words, const std::vector<std::string>& more) {
    words.insert(words.end(), more.begin(), more.end());
    std::string text;
    for (const std::string& w : words) text += (text.empty() ? "" : " ") + quoted(w);
    return text;
  };
  const std::string status = p.status(rung, t.id).string();
  return "#!/bin/bash\n# xyolo sweep: trial " + trial_name(t.id) + " (" + t.label() + ") to rung " +
         std::to_string(rung) + "\nset -u\nif [ -f " + quoted(p.trial(t.id) / "run.json") +
         " ]; then\n  " + line(resume, common) + "\nelse\n  " + line(start, common) + "\nfi > " +
         quoted(p.log(rung, t.id).string()) +
         " 2>&1\ncode=$?\n"
         "# 130 and above: interrupted or killed; the rung is not done\n"
         "if [ $code -lt 128 ]; then echo $code > " +
         quoted(status + ".tmp") + " && mv " + quoted(status + ".tmp") + " " + quoted(status) +
         "; fi\nexit $code\n";
}

int read_status(const fs::path& path) {
  std::ifstream in(path);
  int code = -1;
  return in >> code ? code : -1;
}

pid_t spawn(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0)
    throw std::runtime_error("cannot start " + argv[0]);
  return pid;
}

// A waitpid status as the shell gives it: the exit code, or 128 + the signal.
int exit_code(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int wait_for(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 255;
  return exit_code(status);
}

class Sweep {
 public:
  explicit Sweep(SweepOptions o) : o_(std::move(o)) { p_.dir = absolute(o_.out); }
  SweepResult run();

 private:
  void open();
  void write_state();
  // Runs the scripts of trials `ids` at rung `rung` that are not done; false when interrupted.
  bool run_rung(int rung, const std::vector<int>& ids);
  bool run_local(const std::vector<std::pair<int, fs::path>>& scripts, int rung, size_t done);
  bool run_slurm(const std::vector<std::pair<int, fs::path>>& scripts, int rung);
  TrialResult read_result(int id, int rung) const;
  void measure(TrialResult& r) const;
  void write_leaderboard(const SweepResult& result) const;
  SweepResult tally(const std::map<int, TrialResult>& latest) const;
  void publish(SweepResult& result, const std::string& message);
  void show(const std::string& line) const;
  std::string rung_text(int rung) const;  // "rung 2/3"
  double eta(int rung, size_t left_in_rung) const;

  SweepOptions o_;
  SweepPaths p_;
  SweepSpace space_;
  std::vector<Trial> trials_;
  std::vector<TrialSetup> setups_;
  std::vector<std::vector<int>> rung_trials_;
  std::vector<std::vector<int>> promoted_;
  std::vector<double> trial_rung_seconds_;  // wall time of each trial-rung run here
  int winner_ = -1;
};

void Sweep::open() {
  const fs::path state = p_.dir / "sweep.json";
  if (o_.resume) {
    const nlohmann::json j = read_json(state);
    if (j.is_null())
      throw std::runtime_error(p_.dir.string() + ": no readable sweep.json to resume");
    if (const auto problems = dataset::validate_against_schema(j, "sweep.schema.json");
        !problems.empty())
      throw std::runtime_error(state.string() + ": " + problems.front().message);
    o_.dataset = j["dataset"];
    o_.executor = j["executor"];
    o_.parallel = j.value("parallel", o_.parallel);
    o_.threads = j.value("threads", o_.threads);
    o_.space_file = (p_.dir / "space.yaml").string();
    space_ = read_sweep_space(o_.space_file);
    if (j.contains("criteria_from"))  // absolute, as resolved beside the original space file
      space_.criteria_from =
          j["criteria_from"].is_string()  // a sweep of session 11's first build
              ? std::map<std::string, std::string>{{"", j["criteria_from"].get<std::string>()}}
              : j["criteria_from"].get<std::map<std::string, std::string>>();
    for (const auto& rung : j["rungs"]) {
      rung_trials_.push_back(rung["trials"].get<std::vector<int>>());
      if (rung.contains("promoted")) promoted_.push_back(rung["promoted"].get<std::vector<int>>());
    }
  } else {
    if (fs::exists(p_.dir) && !fs::is_empty(p_.dir))
      throw std::runtime_error(p_.dir.string() +
                               ": exists and is not empty (give --resume to continue that sweep, "
                               "or another -o)");
    if (o_.dataset.empty() || o_.space_file.empty())
      throw std::invalid_argument("a sweep needs a dataset and a space file");
    space_ = read_sweep_space(o_.space_file);
  }
  if (o_.executor != "local" && o_.executor != "slurm")
    throw std::invalid_argument("--executor " + o_.executor + ": local or slurm");
  // Every trial's cfg is made before anything is written: a bad parameter leaves no folder.
  dataset::ReadOptions read;
  read.darknet_lists = {"train"};
  const dataset::Export data = dataset::read_darknet(o_.dataset, read);
  const int classes = int(dataset::class_names_of(data).size());
  const std::vector<dataset::BoxSize> box_fractions = dataset::box_sizes_at(data, 1, 1);
  trials_ = sample_trials(space_);
  for (const Trial& t : trials_) setups_.push_back(trial_setup(space_, t, classes, box_fractions));
  if (!o_.resume) {
    fs::create_directories(p_.dir);
    fs::copy_file(o_.space_file, p_.dir / "space.yaml.tmp", fs::copy_options::overwrite_existing);
    fs::rename(p_.dir / "space.yaml.tmp", p_.dir / "space.yaml");
  }
  fs::create_directories(p_.dir / "cfgs");
  fs::create_directories(p_.dir / "trials");
  fs::create_directories(p_.dir / "logs");
  for (const Trial& t : trials_)
    if (!fs::exists(p_.cfg(t.id)))
      dataset::write_file_atomically(p_.cfg(t.id).string(), setups_[size_t(t.id)].cfg_text);
  if (rung_trials_.empty()) {
    rung_trials_.emplace_back();
    for (const Trial& t : trials_) rung_trials_[0].push_back(t.id);
  }
  write_state();
}

void Sweep::write_state() {
  nlohmann::json j = {{"version", 1},
                      {"dataset", absolute(o_.dataset)},
                      {"executor", o_.executor},
                      {"parallel", o_.parallel},
                      {"threads", o_.threads},
                      {"trials", nlohmann::json::array()},
                      {"rungs", nlohmann::json::array()}};
  if (!space_.criteria_from.empty()) j["criteria_from"] = space_.criteria_from;  // {network: path}
  for (const Trial& t : trials_) {
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [name, value] : t.values) values[name] = value;
    j["trials"].push_back({{"id", t.id}, {"values", values}});
  }
  for (size_t r = 0; r < rung_trials_.size(); ++r) {
    nlohmann::json rung = {{"stop_at", stop_at(space_, int(r))}, {"trials", rung_trials_[r]}};
    if (r < promoted_.size()) rung["promoted"] = promoted_[r];
    j["rungs"].push_back(rung);
  }
  j["winner"] = winner_ >= 0 ? nlohmann::json(winner_) : nlohmann::json(nullptr);
  dataset::write_file_atomically((p_.dir / "sweep.json").string(), j.dump(2) + "\n");
}

// One line per event (a trial started or ended, a rung begun): minutes apart, never throttled.
void Sweep::show(const std::string& line) const {
  if (o_.progress) *o_.progress << "sweep: " << line << "\n" << std::flush;
}

std::string Sweep::rung_text(int rung) const {
  return "rung " + std::to_string(rung + 1) + "/" + std::to_string(space_.rungs);
}

// What is left: this rung's trials, then each later rung's promoted share, at the mean wall
// time of a trial-rung so far, `parallel` at once.
double Sweep::eta(int rung, size_t left_in_rung) const {
  if (trial_rung_seconds_.empty()) return -1;
  double mean = 0;
  for (double s : trial_rung_seconds_) mean += s;
  mean /= double(trial_rung_seconds_.size());
  double runs = double(left_in_rung);
  double n = double(rung_trials_[size_t(rung)].size());
  for (int r = rung + 1; r < space_.rungs; ++r)
    runs += n = std::max(1.0, std::ceil(space_.keep * n));
  const int at_once = o_.executor == "local" ? std::max(1, o_.parallel) : 1;
  return mean * runs / at_once;
}

bool Sweep::run_rung(int rung, const std::vector<int>& ids) {
  fs::create_directories(p_.jobs(rung));
  std::vector<std::pair<int, fs::path>> scripts;
  size_t done = 0;
  for (int id : ids) {
    if (fs::exists(p_.status(rung, id))) {
      ++done;  // finished before a kill or Ctrl-C: not run again
      continue;
    }
    const fs::path script = p_.script(rung, id);
    dataset::write_file_atomically(
        script.string(),
        trial_script(o_, space_, p_, trials_[size_t(id)], setups_[size_t(id)], rung));
    scripts.push_back({id, script});
  }
  if (scripts.empty()) return true;
  return o_.executor == "slurm" ? run_slurm(scripts, rung) : run_local(scripts, rung, done);
}

bool Sweep::run_local(const std::vector<std::pair<int, fs::path>>& scripts, int rung, size_t done) {
  const size_t total = rung_trials_[size_t(rung)].size();
  std::map<pid_t, std::pair<int, Clock::time_point>> running;
  size_t next = 0;
  bool interrupted = false;
  while (next < scripts.size() || !running.empty()) {
    while (!interrupted && next < scripts.size() &&
           running.size() < size_t(std::max(1, o_.parallel))) {
      const pid_t pid = spawn({"bash", scripts[next].second.string()});
      const int id = scripts[next].first;
      running[pid] = {id, Clock::now()};
      show(rung_text(rung) + ": trial " + trial_name(id) + " (" + trials_[size_t(id)].label() +
           ") started");
      ++next;
    }
    if (interrupted && running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const int code = exit_code(status);
    const auto [id, started] = it->second;
    running.erase(it);
    if (code >= 128 || (o_.stop && o_.stop->load())) {
      interrupted = true;
      continue;
    }
    ++done;
    trial_rung_seconds_.push_back(std::chrono::duration<double>(Clock::now() - started).count());
    const double left = eta(rung, total - done);
    show(rung_text(rung) + ": trial " + trial_name(id) + " " +
         (code == 0   ? "done"
          : code == 3 ? "aborted"
                      : "failed") +
         ", " + std::to_string(done) + " of " + std::to_string(total) + " trials" +
         (left >= 0 ? ", ETA " + duration_text(left) : ""));
  }
  return !interrupted;
}

bool Sweep::run_slurm(const std::vector<std::pair<int, fs::path>>& scripts, int rung) {
  // One array job per rung: task k runs the k-th script. sbatch --wait returns when every task
  // has ended; the status files say how each did.
  std::string list;
  for (const auto& [id, script] : scripts) list += " " + quoted(script.string());
  const fs::path array = p_.jobs(rung) / "array.sh";
  dataset::write_file_atomically(
      array.string(),
      "#!/bin/bash\n#SBATCH --job-name=xyolo-sweep-rung-" + std::to_string(rung) +
          "\n#SBATCH --cpus-per-task=" + std::to_string(o_.threads) + "\n#SBATCH --output=" +
          (p_.dir / "logs" / ("slurm-rung-" + std::to_string(rung) + "-%a.out")).string() +
          "\nscripts=(" + list + ")\nexec bash \"${scripts[$SLURM_ARRAY_TASK_ID]}\"\n");
  std::vector<std::string> argv = {"sbatch", "--wait", "--parsable",
                                   "--array=0-" + std::to_string(scripts.size() - 1)};
  if (o_.parallel > 0) argv.back() += "%" + std::to_string(std::max(1, o_.parallel));
  std::stringstream extra(o_.slurm_options);
  for (std::string word; extra >> word;) argv.push_back(word);
  argv.push_back(array.string());
  show(rung_text(rung) + ": " + std::to_string(scripts.size()) +
       " trials submitted to Slurm (sbatch --wait)");
  const int code = wait_for(spawn(argv));
  if (o_.stop && o_.stop->load()) return false;
  for (const auto& [id, script] : scripts)
    if (!fs::exists(p_.status(rung, id)))
      throw std::runtime_error("slurm: trial " + trial_name(id) + " of rung " +
                               std::to_string(rung) + " left no status (sbatch exited " +
                               std::to_string(code) + "; see " + p_.log(rung, id).string() +
                               " and " + (p_.dir / "logs").string() + "/slurm-rung-*.out)");
  return true;
}

TrialResult Sweep::read_result(int id, int rung) const {
  TrialResult r;
  r.id = id;
  r.rung = rung;
  const int code = read_status(p_.status(rung, id));
  const bool last = rung + 1 >= space_.rungs;
  r.status = code < 0    ? "pending"
             : code == 0 ? (last ? "finished" : "paused")
             : code == 3 ? "aborted"
                         : "failed";
  const nlohmann::json model = read_json(p_.trial(id) / "model" / "model.json");
  if (!model.is_null()) {
    const nlohmann::json& t = model["training"];
    r.validation_map = t.value("validation_map50", -1.0);
    r.iterations = t.value("iterations", 0);
    r.seconds = t.value("seconds", 0.0);
    if (model.contains("metrics")) r.test_map = model["metrics"].value("map50", -1.0);
  }
  const nlohmann::json verdict = read_json(p_.trial(id) / "verdict.json");
  if (!verdict.is_null()) r.verdict = verdict.value("verdict", std::string());
  return r;
}

// Latency on this machine (one thread, a network-sized frame, the median of 20 after 3) and the
// weights' size, for the Pareto front.
void Sweep::measure(TrialResult& r) const {
  const fs::path model = p_.trial(r.id) / "model";
  if (!fs::exists(model / "model.weights")) return;
  r.weights_bytes = double(fs::file_size(model / "model.weights"));
  infer::Detector detector((model / "model.cfg").string(), (model / "model.weights").string());
  const int w = detector.network().options().width, h = detector.network().options().height;
  std::vector<uint8_t> frame(size_t(w) * h * 3);
  std::mt19937 rng(1);
  for (auto& v : frame) v = uint8_t(rng());
  std::vector<infer::Detection> out;
  std::vector<double> ms;
  for (int k = 0; k < 23; ++k) {
    const auto start = Clock::now();
    detector.detect({frame.data(), w, h}, out);
    if (k >= 3)
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::nth_element(ms.begin(), ms.begin() + long(ms.size() / 2), ms.end());
  r.latency_ms = ms[ms.size() / 2];
}

void Sweep::write_leaderboard(const SweepResult& result) const {
  std::ostringstream csv;
  csv << "rank,trial";
  for (const auto& [name, values] : space_.parameters) csv << "," << name;
  csv << ",rung,status,verdict,validation_map50,test_map50,iterations,train_seconds,latency_ms,"
         "weights_bytes,pareto\n";
  int rank = 0;
  for (const TrialResult* r : leaderboard_order(result.results)) {
    csv << ++rank << "," << trial_name(r->id);
    for (const auto& [name, value] : trials_[size_t(r->id)].values) csv << "," << value;
    csv << "," << r->rung + 1 << "," << r->status << "," << r->verdict << ","
        << fixed(r->validation_map, 4) << "," << fixed(r->test_map, 4) << "," << r->iterations
        << "," << fixed(r->seconds, 1) << "," << fixed(r->latency_ms, 3) << ","
        << std::llround(r->weights_bytes) << "," << (r->pareto ? 1 : 0) << "\n";
  }
  dataset::write_file_atomically((p_.dir / "leaderboard.csv").string(), csv.str());
}

// The figures of every trial as far as it has run: latency and size for those with a model, the
// Pareto front, the compute spent against every trial to its full budget.
SweepResult Sweep::tally(const std::map<int, TrialResult>& latest) const {
  SweepResult result;
  result.trials = trials_;
  result.winner = winner_;
  for (auto [id, r] : latest) {
    measure(r);
    result.results.push_back(r);
    result.seconds_spent += r.seconds, result.iterations_spent += r.iterations;
  }
  mark_pareto_front(result.results);
  const double n = double(trials_.size());
  result.iterations_full = space_.iterations > 0 ? int(n) * space_.iterations : 0;
  result.seconds_full =
      space_.budget_s > 0
          ? n * space_.budget_s
          : (result.iterations_spent > 0
                 ? result.seconds_spent / result.iterations_spent * result.iterations_full
                 : 0);
  return result;
}

// leaderboard.csv and report.html as they stand: after every rung, so that a long sweep can be
// looked at while it runs.
void Sweep::publish(SweepResult& result, const std::string& message) {
  result.message = message;
  write_leaderboard(result);
  write_sweep_report(o_, space_, result);
}

SweepResult Sweep::run() {
  open();
  std::map<int, TrialResult> latest;
  for (const Trial& t : trials_) latest[t.id] = read_result(t.id, 0);
  for (int rung = 0; rung < space_.rungs && size_t(rung) < rung_trials_.size(); ++rung) {
    const std::vector<int> ids = rung_trials_[size_t(rung)];
    show(rung_text(rung) + ": " + std::to_string(ids.size()) + " trials" +
         (stop_at(space_, rung).empty() ? " to the full budget" : " to " + stop_at(space_, rung)));
    if (!run_rung(rung, ids)) {
      SweepResult result = tally(latest);
      publish(result, "interrupted: continue with xyolo sweep --resume -o " + o_.out);
      return result;
    }
    std::vector<TrialResult> ran;
    for (int id : ids) ran.push_back(latest[id] = read_result(id, rung));
    if (rung + 1 < space_.rungs) {
      if (size_t(rung) >= promoted_.size()) promoted_.push_back(promote(ran, space_.keep));
      if (size_t(rung + 1) >= rung_trials_.size()) rung_trials_.push_back(promoted_[size_t(rung)]);
    }
    write_state();
    if (rung + 1 < space_.rungs) {
      SweepResult so_far = tally(latest);
      publish(so_far, "rung " + std::to_string(rung + 1) + " of " + std::to_string(space_.rungs) +
                          " done: " + std::to_string(rung_trials_.back().size()) +
                          " trials promoted (the sweep is still running)");
    }
    if (rung_trials_.back().empty()) break;  // every trial aborted or failed
  }
  // The winner: the best validation mAP among the trials that ran the furthest.
  int best = -1;
  for (const auto& [id, r] : latest) {
    if (r.status != "finished" && r.status != "paused") continue;
    const TrialResult* b = best < 0 ? nullptr : &latest.at(best);
    if (!b || r.rung > b->rung || (r.rung == b->rung && r.validation_map > b->validation_map))
      best = id;
  }
  winner_ = best;
  if (winner_ >= 0) {
    // The winner's model folder, copied beside and renamed into place.
    const fs::path winner = p_.dir / "winner", building = p_.dir / "winner.tmp";
    fs::remove_all(building);
    fs::copy(p_.trial(winner_) / "model", building, fs::copy_options::recursive);
    fs::remove_all(winner);
    fs::rename(building, winner);
  }
  write_state();
  SweepResult result = tally(latest);
  const TrialResult* w = winner_ >= 0 ? &result.results[size_t(winner_)] : nullptr;
  publish(result,
          !w ? "no trial finished: every one aborted or failed; see " +
                   (p_.dir / "leaderboard.csv").string()
             : "winner trial " + trial_name(winner_) + " (" + trials_[size_t(winner_)].label() +
                   "): validation mAP@0.5 " + pct(std::max(0.0, w->validation_map)) +
                   (w->status == "finished" ? ""
                                            : " (it did not run its whole budget: no trial "
                                              "was left to promote)") +
                   "; " + std::to_string(trials_.size()) + " trials in " +
                   duration_text(result.seconds_spent) + " of training, " + pct(result.saved()) +
                   " less than every trial to its full budget; model in " +
                   (p_.dir / "winner").string() + ", report in " +
                   (p_.dir / "report.html").string());
  return result;
}

}  // namespace

SweepResult run_sweep(const SweepOptions& options) {
  return Sweep(options).run();
}

}  // namespace xyolo::train
