#include "infer_support.h"

#include <cmath>
#include <random>
#include <regex>

#include "test_support.h"

namespace xyolo::testing {

std::string xyolo_cfg_text(bool float_variant) {
  std::string cfg = read_text(std::filesystem::path(source_dir()) / "examples/xyolo.cfg");
  cfg = std::regex_replace(cfg, std::regex("\nbatch=64"), "\nbatch=1");
  if (float_variant) cfg = std::regex_replace(cfg, std::regex("\nxnor=1"), "");
  return cfg;
}

void randomize(infer::Network& net, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::normal_distribution<float> normal(0, 1);
  for (auto& layer : net.layers()) {
    auto* conv = dynamic_cast<infer::ConvolutionalLayer*>(layer.get());
    if (!conv) continue;
    const float scale = std::sqrt(2.f / float(conv->weights.size() / size_t(conv->filters)));
    for (float& w : conv->weights) w = scale * normal(rng);
    for (float& b : conv->biases) b = -.1f + .2f * u(rng);
    for (float& s : conv->scales) s = .5f + u(rng);
    for (float& m : conv->rolling_mean) m = -.2f + .4f * u(rng);
    for (float& v : conv->rolling_variance) v = .5f + 1.5f * u(rng);
    conv->prepare();
  }
}

std::vector<float> random_image(infer::Shape shape, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> image(shape.size());
  for (float& v : image) v = u(rng);
  return image;
}

Mismatch compare(const float* ours, const float* reference, size_t n, double abs, double rel) {
  Mismatch m;
  for (size_t i = 0; i < n; ++i) {
    const double d =
        std::fabs(double(ours[i]) - reference[i]) / (abs + rel * std::fabs(reference[i]));
    if (!(d <= m.worst)) m = {std::isnan(d) ? 1e30 : d, i, ours[i], reference[i]};
  }
  return m;
}

std::vector<float> random_vector(size_t n, std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (float& e : v) e = u(rng);
  return v;
}

}  // namespace xyolo::testing
