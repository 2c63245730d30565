// xyolo: from freshly labelled images to a deployed ball and goal-post detector.
#include <cstdio>
#include <cstdlib>
#include <string>
#ifdef __linux__
#include <unistd.h>
#endif
#include <exception>
#include <iostream>

#include <opencv2/core/utils/logger.hpp>

#include "command.h"

namespace {

// OpenMP's threads spin for a while after each parallel region (libgomp: 300,000 turns by
// default), keeping both cores busy in the training step's gaps, where the loader's workers
// would augment the next batch. A short spin lets them sleep there (xyolo train 564-608 ->
// 566-682 images/s in alternating runs, docs/benchmarks.md). libgomp reads its environment once,
// as it loads, so `train` and `retrain` restart themselves with the setting; a user's own setting
// wins.
void shorten_openmp_spin(int argc, char** argv) {
#ifdef __linux__
  if (argc < 2 || (std::string(argv[1]) != "train" && std::string(argv[1]) != "retrain")) return;
  if (std::getenv("GOMP_SPINCOUNT") || std::getenv("OMP_WAIT_POLICY")) return;
  setenv("GOMP_SPINCOUNT", "2000", 1);
  execv("/proc/self/exe", argv);  // returns only when it failed: train with libgomp's default
#else
  (void)argc, (void)argv;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  shorten_openmp_spin(argc, argv);
  // xyolo reports unreadable images itself, in one line; OpenCV's own warnings would add more.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  CLI::App app{
      "xyolo: turn ImageTagger labels into a Darknet dataset and a ball and goal-post detector"};
  app.require_subcommand(1, 1);
  app.footer("Run 'xyolo COMMAND --help' for a command's options.");
  xyolo::apps::Run run;
  for (auto add : {xyolo::apps::add_synth, xyolo::apps::add_meshes, xyolo::apps::add_validate,
                   xyolo::apps::add_convert, xyolo::apps::add_show, xyolo::apps::add_stats,
                   xyolo::apps::add_info, xyolo::apps::add_detect, xyolo::apps::add_eval,
                   xyolo::apps::add_bench, xyolo::apps::add_augment, xyolo::apps::add_anchors,
                   xyolo::apps::add_train, xyolo::apps::add_loss_check, xyolo::apps::add_export,
                   xyolo::apps::add_retrain, xyolo::apps::add_report, xyolo::apps::add_sweep})
    add(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "xyolo: " << e.what() << "\n"
              << "Run 'xyolo --help' for usage.\n";
    return 2;
  }
  try {
    return run ? run() : 2;
  } catch (const std::exception& e) {
    std::cerr << "xyolo: error: " << e.what() << "\n";
    return 1;
  }
}
