#include "xyolo/train/init.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace xyolo::train {

using infer::ConvolutionalLayer;

namespace {

const ConvolutionalLayer* conv_at(const infer::Network& net, size_t i) {
  return i < net.layers().size() ? dynamic_cast<const ConvolutionalLayer*>(net.layers()[i].get())
                                 : nullptr;
}

bool same_shape(const ConvolutionalLayer& a, const ConvolutionalLayer& b) {
  return a.filters == b.filters && a.size == b.size && a.weights.size() == b.weights.size() &&
         a.batch_normalize == b.batch_normalize;
}

}  // namespace

void initialize_like_darknet(infer::Network& net, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.f, 1.f);
  for (auto& layer : net.layers()) {
    auto* conv = dynamic_cast<ConvolutionalLayer*>(layer.get());
    if (!conv) continue;
    const float scale = std::sqrt(2.f / float(conv->weights.size() / size_t(conv->filters)));
    for (float& w : conv->weights) w = scale * normal(rng);
    std::fill(conv->biases.begin(), conv->biases.end(), 0.f);
    std::fill(conv->scales.begin(), conv->scales.end(), 1.f);
    std::fill(conv->rolling_mean.begin(), conv->rolling_mean.end(), 0.f);
    std::fill(conv->rolling_variance.begin(), conv->rolling_variance.end(), 0.f);
    conv->prepare();
  }
}

InitFromReport init_from(infer::Network& net, const infer::Network& old) {
  InitFromReport report;
  std::string fresh;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    auto* conv = dynamic_cast<ConvolutionalLayer*>(net.layers()[i].get());
    if (!conv) continue;
    const ConvolutionalLayer* before = conv_at(old, i);
    if (before && same_shape(*conv, *before)) {
      conv->biases = before->biases, conv->scales = before->scales;
      conv->rolling_mean = before->rolling_mean;
      conv->rolling_variance = before->rolling_variance;
      conv->weights = before->weights;
      conv->prepare();
      ++report.loaded;
      continue;
    }
    ++report.reinitialized;
    const int patch = int(conv->weights.size() / size_t(conv->filters));
    fresh += (fresh.empty() ? "" : ", ") + std::to_string(i) + " (" +
             std::to_string(conv->filters) + "x" + std::to_string(patch) + " vs " +
             (before ? std::to_string(before->filters) + "x" +
                           std::to_string(before->weights.size() / size_t(before->filters))
                     : std::string("none")) +
             ")";
  }
  report.description = "loaded " + std::to_string(report.loaded) + " of " +
                       std::to_string(report.loaded + report.reinitialized) + " convolutions" +
                       (fresh.empty() ? "" : "; kept fresh: " + fresh);
  return report;
}

void copy_parameters(const infer::Network& from, infer::Network& to) {
  if (from.layers().size() != to.layers().size())
    throw std::invalid_argument("copy_parameters: the networks have different layers");
  for (size_t i = 0; i < from.layers().size(); ++i) {
    const ConvolutionalLayer* a = conv_at(from, i);
    auto* b = dynamic_cast<ConvolutionalLayer*>(to.layers()[i].get());
    if (!a || !b) continue;
    if (!same_shape(*a, *b))
      throw std::invalid_argument("copy_parameters: layer " + std::to_string(i) + " differs");
    b->biases = a->biases, b->scales = a->scales, b->rolling_mean = a->rolling_mean;
    b->rolling_variance = a->rolling_variance, b->weights = a->weights;
    b->prepare();
  }
}

}  // namespace xyolo::train
