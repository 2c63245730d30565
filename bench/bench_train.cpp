// The training engine alone on xYOLO at batch 64: median milliseconds per iteration (forward,
// loss, backward, update) and where the time goes, per layer. Random images and two boxes each, so
// the numbers do not depend on data. Usage: bench_train CFG [iterations] [batch]
#include <cstdio>
#include <cstdlib>
#include <random>

#include "timing.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/init.h"

using namespace xyolo;

int main(int argc, char** argv) {
  if (argc < 2) return std::fprintf(stderr, "usage: %s CFG [iterations] [batch]\n", argv[0]), 2;
  const int runs = argc > 2 ? std::atoi(argv[2]) : 5;
  infer::Network net = infer::Network::from_cfg_file(argv[1]);
  const int batch = argc > 3 ? std::atoi(argv[3]) : net.options().batch;
  train::initialize_like_darknet(net, 1);
  train::Engine engine(net, batch);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<float> images(size_t(batch) * net.input_shape().size());
  for (float& v : images) v = unit(rng);
  std::vector<std::vector<train::TruthBox>> truths(
      size_t(batch), {{0, .5f, .5f, .05f, .05f}, {1, .3f, .7f, .02f, .03f}});
  const auto step = [&] {
    engine.forward_backward(images.data(), truths);
    engine.update(1e-4f, batch);
  };
  step();  // first touch of every buffer, oneDNN's JIT: not counted
  const std::vector<double> f0 = engine.forward_seconds(), b0 = engine.backward_seconds();
  const double ms = bench::median_ms(step, runs, 0);
  const int total_runs = runs;
  std::printf("batch %d: %.1f ms per iteration (median of %d), %.0f images/s\n", batch, ms, runs,
              batch / ms * 1000);
  std::printf("%5s %-28s %10s %10s\n", "layer", "", "fwd ms", "bwd ms");
  double f = 0, b = 0;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const double fi = (engine.forward_seconds()[i] - f0[i]) * 1000 / total_runs,
                 bi = (engine.backward_seconds()[i] - b0[i]) * 1000 / total_runs;
    f += fi, b += bi;
    std::printf("%5zu %-28.28s %10.2f %10.2f\n", i, net.layers()[i]->summary().c_str(), fi, bi);
  }
  std::printf("%5s %-28s %10.2f %10.2f (means over the %d timed iterations)\n", "", "total", f, b,
              total_runs);
  return 0;
}
