// The training engine alone on xYOLO at batch 64: median milliseconds per iteration (forward,
// loss, backward, update) and where the time goes, per layer, with the achieved GFLOP/s of each
// layer's passes against this core's measured FMA peak (a roofline's ceiling); and the same for
// inference (libinfer, one image, one thread). Random images and two boxes each, so the numbers do
// not depend on data. Usage: bench_train CFG [iterations] [batch] [threads]
#include <immintrin.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "timing.h"
#include "xyolo/train/engine.h"
#include "xyolo/train/fast_kernels.h"
#include "xyolo/train/init.h"

using namespace xyolo;

namespace {

// One core's float peak, measured: 12 independent chains of fused multiply-adds on the widest
// vectors this CPU has (AVX-512 or AVX2), so that latency hides behind throughput.
constexpr long kTurns = 20'000'000;

double gflops(double seconds, int lanes) {
  return 2.0 * lanes * 12 * double(kTurns) / seconds / 1e9;
}

__attribute__((target("avx512f"))) double peak_avx512() {
  const __m512 a = _mm512_set1_ps(.999f), b = _mm512_set1_ps(1e-7f);
  __m512 acc[12];
  for (__m512& v : acc) v = a;
  const auto start = std::chrono::steady_clock::now();
  for (long t = 0; t < kTurns; ++t)
    for (__m512& v : acc) v = _mm512_fmadd_ps(v, a, b);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  float sink = 0;
  for (__m512& v : acc) sink += _mm512_reduce_add_ps(v);
  if (sink == 12345.f) std::printf(" ");  // keeps the loop
  return gflops(s, 16);
}

__attribute__((target("avx2,fma"))) double peak_avx2() {
  const __m256 a = _mm256_set1_ps(.999f), b = _mm256_set1_ps(1e-7f);
  __m256 acc[12];
  for (__m256& v : acc) v = a;
  const auto start = std::chrono::steady_clock::now();
  for (long t = 0; t < kTurns; ++t)
    for (__m256& v : acc) v = _mm256_fmadd_ps(v, a, b);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  float lanes[8], sink = 0;
  for (__m256& v : acc) {
    _mm256_storeu_ps(lanes, v);
    sink += lanes[0];
  }
  if (sink == 12345.f) std::printf(" ");
  return gflops(s, 8);
}

double measured_peak_gflops(const char*& isa) {
  if (__builtin_cpu_supports("avx512f")) return isa = "AVX-512", peak_avx512();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return isa = "AVX2", peak_avx2();
  return isa = "none", 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2)
    return std::fprintf(stderr, "usage: %s CFG [iterations] [batch] [threads]\n", argv[0]), 2;
  const int runs = argc > 2 ? std::atoi(argv[2]) : 5;
  infer::Network net = infer::Network::from_cfg_file(argv[1]);
  const int batch = argc > 3 ? std::atoi(argv[3]) : net.options().batch;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
  train::set_training_threads(threads);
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
  const char* isa = "";
  const double peak = measured_peak_gflops(isa);
  std::printf("one core's measured FMA peak (%s): %.1f GFLOP/s\n", isa, peak);
  // Training runs XNOR layers as float convolutions of binarised values (Darknet's training), so
  // their binary operations count as float work here; backward is taken as twice forward (the
  // gradients of the inputs and of the weights).
  std::printf("%5s %-28s %9s %9s %8s %8s %7s\n", "layer", "", "fwd ms", "bwd ms", "fwd GF/s",
              "bwd GF/s", "% peak");
  double f = 0, b = 0;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const double fi = (engine.forward_seconds()[i] - f0[i]) * 1000 / total_runs,
                 bi = (engine.backward_seconds()[i] - b0[i]) * 1000 / total_runs;
    f += fi, b += bi;
    const double flops = (net.layers()[i]->float_ops() + net.layers()[i]->binary_ops()) * batch;
    const double fwd = fi > 0 ? flops / (fi / 1000) / 1e9 : 0,
                 bwd = bi > 0 ? 2 * flops / (bi / 1000) / 1e9 : 0;
    std::printf("%5zu %-28.28s %9.2f %9.2f %8.1f %8.1f %7.1f\n", i,
                net.layers()[i]->summary().c_str(), fi, bi, fwd, bwd,
                flops > 0 && peak > 0
                    ? 100 * 3 * flops / ((fi + bi) / 1000) / 1e9 / (peak * threads)
                    : 0.0);
  }
  std::printf(
      "%5s %-28s %9.2f %9.2f (means over the %d timed iterations; %% peak: both passes "
      "against %d cores' peak)\n",
      "", "total", f, b, total_runs, threads);

  // Inference: libinfer's network, one image, one thread, its own kernels (XNOR as bits).
  infer::Network runtime = infer::Network::from_cfg_file(argv[1]);
  std::vector<float> image(runtime.input_shape().size(), .5f);
  std::vector<double> seconds;
  for (int k = 0; k < 20; ++k) runtime.forward(image.data());
  const int frames = 200;
  for (int k = 0; k < frames; ++k) runtime.forward_timed(image.data(), seconds);
  std::printf("\ninference, 1 thread (%d frames): %5s %-28s %9s %8s %7s\n", frames, "layer", "",
              "ms", "GF/s", "% peak");
  double total = 0;
  for (size_t i = 0; i < runtime.layers().size(); ++i) {
    const infer::Layer& l = *runtime.layers()[i];
    const double ms = seconds[i] * 1000 / frames, flops = l.float_ops();
    total += ms;
    std::printf("%5zu %-28.28s %9.4f %8.1f %7.1f%s\n", i, l.summary().c_str(), ms,
                ms > 0 && flops > 0 ? flops / (ms / 1000) / 1e9 : 0.0,
                ms > 0 && flops > 0 && peak > 0 ? 100 * flops / (ms / 1000) / 1e9 / peak : 0.0,
                l.binary_ops() > 0 ? "  (XNOR: bit operations, not counted)" : "");
  }
  std::printf("%5s %-28s %9.4f\n", "", "total", total);
  return 0;
}
