// xyolo info MODEL: Darknet's layer table with parameters and operations, XNOR counted apart.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "model_files.h"
#include "xyolo/infer/network.h"

namespace xyolo::apps {

static std::string shape_text(infer::Shape s) {
  char text[48];
  std::snprintf(text, sizeof text, "%4d x%4d x%4d", s.w, s.h, s.c);
  return text;
}

static int run_info(const ModelOptions& o) {
  const bool cfg_only = !o.cfg.empty() && o.weights.empty();
  infer::Network net = infer::Network::from_cfg_file(cfg_only ? o.cfg : resolve_model(o).cfg);
  std::printf("%5s  %-26s %-18s    %-18s %10s %9s %9s\n", "layer", "type", "input", "output",
              "params", "BFLOPs", "BOPs xnor");
  size_t parameters = 0;
  double flops = 0, binary = 0;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const infer::Layer& l = *net.layers()[i];
    std::printf("%5zu  %-26s %-18s -> %-18s %10zu %9.4f %9.4f\n", i, l.summary().c_str(),
                shape_text(l.in_shapes.empty() ? infer::Shape{} : l.in_shapes[0]).c_str(),
                shape_text(l.out_shape).c_str(), l.parameter_count(), l.float_ops() / 1e9,
                l.binary_ops() / 1e9);
    parameters += l.parameter_count();
    flops += l.float_ops();
    binary += l.binary_ops();
  }
  std::printf("parameters: %zu (%zu bytes as .weights, with the 20-byte header)\n", parameters,
              20 + 4 * parameters);
  std::printf(
      "float operations: %.4f BFLOPs; XNOR layers: %.4f B binary ops; both counted as FLOPs (as "
      "the paper "
      "does): %.4f BFLOPs\n",
      flops / 1e9, binary / 1e9, (flops + binary) / 1e9);
  return 0;
}

void add_info(CLI::App& app, Run& run) {
  auto o = std::make_shared<ModelOptions>();
  CLI::App* c =
      app.add_subcommand("info", "layer table, parameters, size, BFLOPs (XNOR counted apart)");
  add_model_options(*c, *o);
  c->callback([o, &run] { run = [o] { return run_info(*o); }; });
}

}  // namespace xyolo::apps
