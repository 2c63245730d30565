// Conversion speed on the real samples of ../shared/data (skipped with a message when absent):
//   TORSO-21 500 images, labels only: parse + schema-validate + convert (target < 0.2 s);
//   robocup_ml 573 images: check + decode + resize to 256x256 + write (target >= 300 images/s);
//   mesh scenes at 640x480, drawn without writing (bench/synth.sh times the whole command).
// Run: build/bench/bench_dataset --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <unistd.h>

#include <filesystem>

#include <benchmark/benchmark.h>

#include "xyolo/dataset/dataset.h"
#include "xyolo/dataset/scene.h"

namespace fs = std::filesystem;
using namespace xyolo::dataset;

namespace {

std::string shared(const std::string& relative) {
  const fs::path path = fs::path(XYOLO_SHARED_DATA) / relative;
  return fs::exists(path) ? path.string() : "";
}

void BM_TorsoParseValidateConvert(benchmark::State& state) {
  const std::string path = shared("torso21/annotations-500.yaml");
  if (path.empty()) return state.SkipWithError("../shared/data/torso21 is absent");
  DatasetOptions options;
  options.use_images = false;
  for (auto _ : state) {
    Report report;
    PreparedDataset data = prepare_dataset({{path, ""}}, options, report);
    benchmark::DoNotOptimize(data);
    if (report.counts().images != 500) state.SkipWithError("unexpected image count");
  }
  state.SetItemsProcessed(state.iterations() * 500);
}
BENCHMARK(BM_TorsoParseValidateConvert)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TorsoYamlParseOnly(benchmark::State& state) {
  const std::string path = shared("torso21/annotations-500.yaml");
  if (path.empty()) return state.SkipWithError("../shared/data/torso21 is absent");
  for (auto _ : state) benchmark::DoNotOptimize(read_imagetagger_yaml(path));
}
BENCHMARK(BM_TorsoYamlParseOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RobocupConvertResize256(benchmark::State& state) {
  const std::string lines = shared("robocup_ml.imagetagger.txt"),
                    images = shared("robocup_ml/images");
  if (lines.empty() || images.empty())
    return state.SkipWithError("../shared/data/robocup_ml is absent");
  const fs::path out = fs::temp_directory_path() / ("xyolo-bench-" + std::to_string(getpid()));
  DatasetOptions options;
  options.threads = int(state.range(0));
  WriteOptions write;
  write.resize = std::make_pair(256, 256);
  write.overwrite = true;
  size_t images_done = 0;
  for (auto _ : state) {
    Report report;
    const PreparedDataset data = prepare_dataset({{lines, images}}, options, report);
    write_darknet_dataset(data, out.string(), options, write, report);
    images_done += data.images.size();
  }
  fs::remove_all(out);
  state.counters["images_per_s"] =
      benchmark::Counter(double(images_done), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RobocupConvertResize256)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// Mesh scenes (issue 16), drawn only (no JPEG): the same 64 scenes in turn, at the default
// supersampling (Arg 1) and at 2x.
void BM_MeshScene640x480(benchmark::State& state) {
  SceneConfig config;
  config.supersampling = int(state.range(0));
  const MeshSceneRenderer renderer(config);
  uint64_t i = 0;
  for (auto _ : state) {
    std::mt19937_64 rng(1000003u + i++ % 64);
    benchmark::DoNotOptimize(renderer.render(rng));
  }
  state.SetItemsProcessed(int64_t(state.iterations()));
}
BENCHMARK(BM_MeshScene640x480)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
