// xyolo convert EXPORT... --images DIR -o OUT: ingest, validate, convert, split and write.
#include <iostream>

#include "command.h"
#include "dataset_options.h"

namespace xyolo::apps {

struct ConvertOptions {
  ExportOptions input;
  std::string out;
  std::string resize;  // "WxH"
  bool absolute_paths = false;
  std::string image_mode = "hardlink";
  bool overwrite = false;
};

static dataset::WriteOptions write_options(const ConvertOptions& o) {
  dataset::WriteOptions w;
  if (!o.resize.empty()) w.resize = parse_size(o.resize, "--resize");
  w.absolute_paths = o.absolute_paths;
  w.overwrite = o.overwrite;
  if (o.image_mode == "hardlink")
    w.image_mode = dataset::ImageMode::kHardlink;
  else if (o.image_mode == "symlink")
    w.image_mode = dataset::ImageMode::kSymlink;
  else if (o.image_mode == "copy")
    w.image_mode = dataset::ImageMode::kCopy;
  else
    throw std::invalid_argument("--image-mode: expected hardlink, symlink or copy");
  return w;
}

static int run_convert(const ConvertOptions& o) {
  const dataset::DatasetOptions options = dataset_options(o.input);
  const dataset::WriteOptions write = write_options(o);
  dataset::Report report;
  const dataset::PreparedDataset data =
      dataset::prepare_dataset(export_inputs(o.input), options, report);
  (report.ok(options.strict) ? std::cout : std::cerr) << report.summary(options.strict);
  if (!report.ok(options.strict)) {
    std::cerr << "xyolo: error: " << report.errors() << " error(s), " << report.warnings()
              << " warning(s) in the inputs: nothing written (see above)\n";
    return 1;
  }
  const dataset::WriteSummary summary =
      dataset::write_darknet_dataset(data, o.out, options, write, report);
  std::cout << summary.text() << "wrote " << o.out << "\n";
  return 0;
}

void add_convert(CLI::App& app, Run& run) {
  auto o = std::make_shared<ConvertOptions>();
  CLI::App* c = app.add_subcommand(
      "convert", "exports -> validated, split Darknet dataset (obj.data, lists, labels)");
  add_export_options(*c, o->input);
  c->add_option("-o,--out", o->out, "output dataset folder (must not exist, unless --overwrite)")
      ->required();
  c->add_option("--resize", o->resize,
                "stretch images to WxH (e.g. 256x256); labels are unchanged");
  c->add_flag("--absolute-paths", o->absolute_paths, "absolute paths in obj.data and the lists");
  c->add_option("--image-mode", o->image_mode, "hardlink, symlink or copy (without --resize)")
      ->capture_default_str();
  c->add_flag("--overwrite", o->overwrite,
              "replace an existing dataset xyolo wrote (one with a valid dataset.json)");
  c->callback([o, &run] { run = [o] { return run_convert(*o); }; });
}

}  // namespace xyolo::apps
