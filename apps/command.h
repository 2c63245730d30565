// Each xyolo subcommand lives in its own file: it adds its options to the parser and, when chosen,
// sets `run` to the function that does the work. `run` returns the exit code.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace xyolo::apps {

using Run = std::function<int()>;

void add_convert(CLI::App& app, Run& run);
void add_validate(CLI::App& app, Run& run);
void add_show(CLI::App& app, Run& run);
void add_stats(CLI::App& app, Run& run);
void add_synth(CLI::App& app, Run& run);
void add_meshes(CLI::App& app, Run& run);
void add_retrain(CLI::App& app, Run& run);
void add_report(CLI::App& app, Run& run);
void add_info(CLI::App& app, Run& run);
void add_detect(CLI::App& app, Run& run);
void add_eval(CLI::App& app, Run& run);
void add_bench(CLI::App& app, Run& run);
void add_augment(CLI::App& app, Run& run);
void add_loss_check(CLI::App& app, Run& run);
void add_train(CLI::App& app, Run& run);
void add_anchors(CLI::App& app, Run& run);  // anchors and init-cfg
void add_export(CLI::App& app, Run& run);
void add_sweep(CLI::App& app, Run& run);

}  // namespace xyolo::apps
