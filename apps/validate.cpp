// xyolo validate EXPORT... --images DIR: every problem in the inputs, nothing written.
#include <iostream>

#include "command.h"
#include "dataset_options.h"

namespace xyolo::apps {

struct ValidateOptions {
  ExportOptions input;
  std::string report;  // JSON report path
};

static int run_validate(const ValidateOptions& o) {
  const dataset::DatasetOptions options = dataset_options(o.input);
  dataset::Report report;
  dataset::PreparedDataset data = dataset::prepare_dataset(export_inputs(o.input), options, report);
  if (options.use_images) dataset::check_images_decode(data, options, report);
  (report.ok(options.strict) ? std::cout : std::cerr) << report.summary(options.strict);
  if (!o.report.empty())
    dataset::write_file_atomically(
        o.report, dataset::validation_report_json(data, report, options.strict).dump(2) + "\n");
  return report.ok(options.strict) ? 0 : 1;
}

void add_validate(CLI::App& app, Run& run) {
  auto o = std::make_shared<ValidateOptions>();
  CLI::App* c = app.add_subcommand("validate",
                                   "check exports and images, report every problem, write nothing");
  add_export_options(*c, o->input);
  c->add_option("--report", o->report,
                "also write the JSON report (schemas/validation-report.schema.json)");
  c->callback([o, &run] { run = [o] { return run_validate(*o); }; });
}

}  // namespace xyolo::apps
