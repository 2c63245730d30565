// xyolo bench MODEL: latency from an 8-bit RGB frame at network size to final boxes; warm-up, then
// the median over repeated runs.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "model_files.h"
#include "runtime_options.h"
#include "xyolo/dataset/synth.h"
#include "xyolo/infer/kernels.h"

namespace xyolo::apps {

struct BenchOptions {
  ModelOptions model;
  RuntimeOptions runtime;
  int runs = 200;
  int warmup = 20;
  bool layers = false;
  std::string image;  // the frame to time; default: a synthetic field scene
};

// An 8-bit RGB frame at network size: the image given, else a synthetic scene (a random-noise
// frame would make every anchor a candidate and time NMS instead of the network).
static std::vector<uint8_t> bench_frame(const std::string& path, int w, int h) {
  cv::Mat bgr;
  if (!path.empty()) {
    bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty()) throw std::runtime_error(path + ": image cannot be read");
  } else {
    std::mt19937_64 rng(1);
    bgr = dataset::FlatSceneRenderer(w, h).render(rng).image;
  }
  cv::Mat resized, rgb;
  cv::resize(bgr, resized, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
  return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

// Mean milliseconds per layer over the timed runs, as a table.
static void print_layer_times(infer::Detector& detector, const BenchOptions& o) {
  infer::Network& net = detector.network();
  std::vector<float> input(net.input_shape().size(), .5f);
  std::vector<double> seconds;
  for (int i = 0; i < o.runs; ++i) net.forward_timed(input.data(), seconds);
  double total = 0;
  for (double s : seconds) total += s;
  for (size_t i = 0; i < seconds.size(); ++i)
    std::printf("%5zu  %-26s %8.4f ms  %5.1f%%\n", i, net.layers()[i]->summary().c_str(),
                1e3 * seconds[i] / o.runs, 100 * seconds[i] / total);
  std::printf("network forward: %.4f ms (mean)\n", 1e3 * total / o.runs);
}

// Median milliseconds per frame of one detector on its own thread.
static double median_ms(infer::Detector& detector, const std::vector<uint8_t>& frame, int w, int h,
                        const BenchOptions& o, const infer::Thresholds& t) {
  for (int i = 0; i < o.warmup; ++i) detector.detect(frame.data(), w, h, t);
  std::vector<double> ms;
  for (int i = 0; i < o.runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    detector.detect(frame.data(), w, h, t);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

static int run_bench(const BenchOptions& o) {
  if (o.runs < 1 || o.runtime.threads < 1)
    throw std::invalid_argument("--runs and --threads must be at least 1");
  const ModelFiles files = resolve_model(o.model);
  std::vector<std::unique_ptr<infer::Detector>> detectors;
  for (int t = 0; t < o.runtime.threads; ++t)
    detectors.push_back(std::make_unique<infer::Detector>(files.cfg, files.weights));
  const int w = detectors[0]->network().options().width,
            h = detectors[0]->network().options().height;
  const std::vector<uint8_t> frame = bench_frame(o.image, w, h);
  const infer::Thresholds t = o.runtime.thresholds(files);
  if (o.layers) print_layer_times(*detectors[0], o);
  std::vector<double> medians(detectors.size());
  std::vector<std::thread> pool;
  for (size_t k = 0; k < detectors.size(); ++k)
    pool.emplace_back([&, k] { medians[k] = median_ms(*detectors[k], frame, w, h, o, t); });
  for (auto& th : pool) th.join();
  std::sort(medians.begin(), medians.end());
  const double ms = medians[medians.size() / 2];
  const double fps = 1000.0 / ms * double(detectors.size());
  if (o.runtime.json) {
    std::cout << nlohmann::json{{"ms_per_frame", ms},
                                {"fps", fps},
                                {"threads", o.runtime.threads},
                                {"kernel", infer::kernels::active_kernel()}}
                     .dump()
              << "\n";
  } else {
    std::printf(
        "%dx%d, %d thread(s), kernel %s: %.3f ms per frame (median of %d after %d warm-up), %.1f "
        "frames/s\n",
        w, h, o.runtime.threads, infer::kernels::active_kernel(), ms, o.runs, o.warmup, fps);
  }
  return 0;
}

void add_bench(CLI::App& app, Run& run) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* c =
      app.add_subcommand("bench", "latency per frame: warm-up, then the median over repeated runs");
  add_model_options(*c, o->model);
  c->add_option("--runs", o->runs, "timed runs")->capture_default_str();
  c->add_option("--warmup", o->warmup, "untimed runs first")->capture_default_str();
  c->add_flag("--layers", o->layers, "also print the mean time of every layer");
  c->add_option("--image", o->image,
                "time this image (resized to the network size); default: a synthetic scene");
  add_runtime_options(*c, o->runtime);
  c->callback([o, &run] { run = [o] { return run_bench(*o); }; });
}

}  // namespace xyolo::apps
