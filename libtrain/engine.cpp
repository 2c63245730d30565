#include "xyolo/train/engine.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "xyolo/train/optimizer.h"
#include "xyolo/train/xnor.h"

namespace xyolo::train {

using infer::ConvolutionalLayer;
using infer::MaxpoolLayer;
using infer::RouteLayer;
using infer::UpsampleLayer;
using infer::YoloLayer;

Engine::Engine(infer::Network& net, int batch, Kernels kernels)
    : net_(net),
      batch_(batch),
      layers_(net.layers().size()),
      forward_seconds_(layers_.size(), 0.0),
      backward_seconds_(layers_.size(), 0.0) {
  const char* choice = std::getenv("XYOLO_TRAIN_KERNELS");
  reference_ = kernels == Kernels::kReference || (choice && std::string(choice) == "reference");
  plan_activations();
  for (size_t i = 0; i < layers_.size(); ++i) {
    const infer::Layer& l = *net.layers()[i];
    LayerState& s = layers_[i];
    if (auto* conv = dynamic_cast<const ConvolutionalLayer*>(&l)) {
      if (conv->batch_normalize) {
        s.mean.resize(conv->filters), s.variance.resize(conv->filters);
        s.d_scales.assign(conv->filters, 0.f);
      }
      s.d_weights.assign(conv->weights.size(), 0.f);
      s.d_biases.assign(conv->filters, 0.f);
      s.v_weights.assign(conv->weights.size(), 0.f);
      s.v_biases.assign(conv->filters, 0.f);
      if (conv->batch_normalize) s.v_scales.assign(conv->filters, 0.f);
    }
  }
}

bool Engine::can_pool_into_next(size_t i) const {
  const auto& layers = net_.layers();
  auto* conv = dynamic_cast<const ConvolutionalLayer*>(layers[i].get());
  if (reference_ || !conv || !conv->batch_normalize || conv->xnor ||
      conv->activation != infer::Activation::kLeaky || i + 1 >= layers.size())
    return false;
  auto* pool = dynamic_cast<const MaxpoolLayer*>(layers[i + 1].get());
  if (!pool || pool->sources != std::vector<int>{int(i)} ||
      !maxpool_is_2x2_stride_2(pool->in_shapes[0], pool->out_shape, pool->size, pool->stride,
                               pool->padding))
    return false;
  for (size_t j = i + 2; j < layers.size(); ++j)
    for (int source : layers[j]->sources)
      if (source == int(i)) return false;
  return true;
}

void Engine::plan_activations() {
  for (size_t i = 0; i < layers_.size(); ++i) {
    const infer::Layer& l = *net_.layers()[i];
    LayerState& s = layers_[i];
    s.pools_next = can_pool_into_next(i);
    s.pool_winners.resize(s.pools_next ? batch_ * net_.layers()[i + 1]->out_shape.size() : 0);
    const size_t out = s.pools_next ? 0 : size_t(batch_) * l.out_shape.size();
    s.output.resize(out);
    s.d_output.assign(out, 0.f);
    const size_t whole = size_t(batch_) * l.out_shape.size();  // stored or not
    auto* conv = dynamic_cast<const ConvolutionalLayer*>(&l);
    if (conv && conv->batch_normalize) {
      s.pre_norm.resize(whole);
      if (reference_) s.normalized.resize(whole);
    }
    if (dynamic_cast<const MaxpoolLayer*>(&l)) s.argmax.resize(out);
  }
}

void Engine::resize_input(int width, int height) {
  if (width == net_.options().width && height == net_.options().height) return;
  net_.resize(width, height);
  plan_activations();
}

void Engine::conv_forward(float* y, const float* x, const float* w, const ConvShape& cs,
                          std::vector<double>* moments) {
  if (reference_)
    conv2d_forward(y, x, w, cs, columns_);
  else
    conv2d_forward_fast(y, x, w, cs, workspace_, moments);
}

void Engine::conv_backward(float* d_in, float* d_w, const float* d_y, const float* x,
                           const float* w, const ConvShape& cs) {
  if (reference_)
    conv2d_backward(d_in, d_w, d_y, x, w, cs, columns_);
  else
    conv2d_backward_fast(d_in, d_w, d_y, x, w, cs, workspace_);
}

const float* Engine::input_of(size_t i, size_t k, const float* images) const {
  const int source = net_.layers()[i]->sources[k];
  return source < 0 ? images : layers_[size_t(source)].output.data();
}

float* Engine::input_gradient_of(size_t i, size_t k) {
  const int source = net_.layers()[i]->sources[k];
  return source < 0 ? nullptr : layers_[size_t(source)].d_output.data();
}

void Engine::forward_layer(size_t i, const float* images) {
  if (i > 0 && layers_[i - 1].pools_next) return;  // the convolution before it did the pooling
  infer::Layer& layer = *net_.layers()[i];
  LayerState& s = layers_[i];
  const Shape in = layer.in_shapes[0], out = layer.out_shape;
  const int spatial = out.h * out.w;
  if (auto* conv = dynamic_cast<ConvolutionalLayer*>(&layer)) {
    ConvShape cs{batch_, in, out, conv->size, conv->stride, conv->padding};
    const float* x = input_of(i, 0, images);
    float* y = conv->batch_normalize ? s.pre_norm.data() : s.output.data();
    // The fast path fills it where it can take the moments on the way, else empties it.
    std::vector<double>* moments = conv->batch_normalize ? &moments_ : nullptr;
    if (conv->xnor) {
      binarize_input(s.binary_input, x, size_t(batch_) * in.size());
      binarize_weights(s.binary_weights, conv->weights, conv->filters);
      conv_forward(y, s.binary_input.data(), s.binary_weights.data(), cs, moments);
    } else {
      conv_forward(y, x, conv->weights.data(), cs, moments);
    }
    if (conv->batch_normalize && reference_) {
      batchnorm_forward_train(s.output.data(), s.normalized.data(), s.mean.data(),
                              s.variance.data(), s.pre_norm.data(), conv->scales.data(),
                              conv->biases.data(), conv->rolling_mean.data(),
                              conv->rolling_variance.data(), batch_, conv->filters, spatial);
      activation_forward(s.output.data(), s.output.size(), conv->activation);
    } else if (conv->batch_normalize) {
      if (moments_.empty())
        moments_ = batch_moments(s.pre_norm.data(), batch_, conv->filters, spatial);
      batchnorm_statistics(moments_.data(), double(batch_) * spatial, conv->filters, s.mean.data(),
                           s.variance.data(), conv->rolling_mean.data(),
                           conv->rolling_variance.data());
      if (s.pools_next) {
        LayerState& pool = layers_[i + 1];
        batchnorm_leaky_maxpool(pool.output.data(), pool.argmax.data(), s.pool_winners.data(),
                                s.pre_norm.data(), s.mean.data(), s.variance.data(),
                                conv->scales.data(), conv->biases.data(), batch_, out,
                                net_.layers()[i + 1]->out_shape);
      } else {
        batchnorm_activation_apply(s.output.data(), s.pre_norm.data(), s.mean.data(),
                                   s.variance.data(), conv->scales.data(), conv->biases.data(),
                                   batch_, conv->filters, spatial, conv->activation);
      }
    } else {
      bias_forward(s.output.data(), conv->biases.data(), batch_, conv->filters, spatial);
      activation_forward(s.output.data(), s.output.size(), conv->activation);
    }
  } else if (auto* pool = dynamic_cast<MaxpoolLayer*>(&layer)) {
    (reference_ ? maxpool_forward : maxpool_forward_fast)(s.output.data(), s.argmax.data(),
                                                          input_of(i, 0, images), batch_, in, out,
                                                          pool->size, pool->stride, pool->padding);
  } else if (auto* up = dynamic_cast<UpsampleLayer*>(&layer)) {
    upsample_forward(s.output.data(), input_of(i, 0, images), batch_, in, up->stride, up->scale);
  } else if (auto* route = dynamic_cast<RouteLayer*>(&layer)) {
    std::vector<const float*> parts;
    std::vector<size_t> sizes;
    for (size_t k = 0; k < layer.sources.size(); ++k)
      parts.push_back(input_of(i, k, images)), sizes.push_back(layer.in_shapes[k].size());
    route_forward(s.output.data(), parts, sizes, batch_, route->groups, route->group_id);
  } else if (auto* yolo = dynamic_cast<YoloLayer*>(&layer)) {
    const float* x = input_of(i, 0, images);
    for (int b = 0; b < batch_; ++b)
      yolo->forward({x + size_t(b) * in.size()}, s.output.data() + size_t(b) * out.size());
  }
}

void Engine::backward_layer(size_t i, const float* images) {
  if (i > 0 && layers_[i - 1].pools_next) return;  // the convolution before it reads its gradient
  infer::Layer& layer = *net_.layers()[i];
  LayerState& s = layers_[i];
  const Shape in = layer.in_shapes[0], out = layer.out_shape;
  const int spatial = out.h * out.w;
  if (auto* conv = dynamic_cast<ConvolutionalLayer*>(&layer)) {
    const float* d_conv = nullptr;
    if (conv->batch_normalize && reference_) {
      scratch_.assign(s.d_output.size(), 0.f);
      activation_backward(scratch_.data(), s.d_output.data(), s.output.data(), s.output.size(),
                          conv->activation);
      pre_norm_gradient_.assign(scratch_.size(), 0.f);
      batchnorm_backward(pre_norm_gradient_.data(), s.d_scales.data(), s.d_biases.data(),
                         scratch_.data(), s.pre_norm.data(), s.normalized.data(), s.mean.data(),
                         s.variance.data(), conv->scales.data(), batch_, conv->filters, spatial);
      d_conv = pre_norm_gradient_.data();
    } else if (conv->batch_normalize) {
      const LayerState* pool = s.pools_next ? &layers_[i + 1] : nullptr;
      const BatchnormGradient gradient =
          pool
              ? BatchnormGradient(
                    s.d_scales.data(), s.d_biases.data(),
                    PooledGradient{
                        pool->d_output.data(), pool->argmax.data(), s.pool_winners.data(),
                        int(net_.layers()[i + 1]->out_shape.h * net_.layers()[i + 1]->out_shape.w)},
                    s.pre_norm.data(), s.mean.data(), s.variance.data(), conv->scales.data(),
                    conv->biases.data(), batch_, conv->filters, spatial)
              : BatchnormGradient(s.d_scales.data(), s.d_biases.data(), s.d_output.data(),
                                  s.output.data(), s.pre_norm.data(), s.mean.data(),
                                  s.variance.data(), conv->scales.data(), conv->biases.data(),
                                  batch_, conv->filters, spatial, conv->activation);
      if (!conv->xnor) {  // the second half fused into the convolution's backward
        const ConvShape cs{batch_, in, out, conv->size, conv->stride, conv->padding};
        conv2d_backward_fast(input_gradient_of(i, 0), s.d_weights.data(), gradient,
                             input_of(i, 0, images), conv->weights.data(), cs, workspace_);
        return;
      }
      pre_norm_gradient_.resize(s.d_output.size());
      gradient.all(pre_norm_gradient_.data(), batch_);
      d_conv = pre_norm_gradient_.data();
    } else {
      // dL/d(pre-activation) = dL/dy * f'(y), into scratch_ so d_output stays as the consumers
      // left it.
      scratch_.assign(s.d_output.size(), 0.f);
      activation_backward(scratch_.data(), s.d_output.data(), s.output.data(), s.output.size(),
                          conv->activation);
      bias_backward(s.d_biases.data(), scratch_.data(), batch_, conv->filters, spatial);
      d_conv = scratch_.data();
    }
    ConvShape cs{batch_, in, out, conv->size, conv->stride, conv->padding};
    float* d_in = input_gradient_of(i, 0);
    if (conv->xnor)
      reference_ ? xnor_conv2d_backward(d_in, s.d_weights.data(), d_conv, input_of(i, 0, images),
                                        s.binary_input, s.binary_weights, cs, columns_)
                 : xnor_conv2d_backward(d_in, s.d_weights.data(), d_conv, input_of(i, 0, images),
                                        s.binary_input, s.binary_weights, cs, workspace_);
    else
      conv_backward(d_in, s.d_weights.data(), d_conv, input_of(i, 0, images), conv->weights.data(),
                    cs);
  } else if (dynamic_cast<MaxpoolLayer*>(&layer)) {
    if (float* d_in = input_gradient_of(i, 0))
      maxpool_backward_batched(d_in, s.d_output.data(), s.argmax.data(), batch_, out.size());
  } else if (auto* up = dynamic_cast<UpsampleLayer*>(&layer)) {
    if (float* d_in = input_gradient_of(i, 0))
      upsample_backward(d_in, s.d_output.data(), batch_, in, up->stride, up->scale);
  } else if (auto* route = dynamic_cast<RouteLayer*>(&layer)) {
    std::vector<float*> parts;
    std::vector<size_t> sizes;
    for (size_t k = 0; k < layer.sources.size(); ++k)
      parts.push_back(input_gradient_of(i, k)), sizes.push_back(layer.in_shapes[k].size());
    route_backward(parts, s.d_output.data(), sizes, batch_, route->groups, route->group_id);
  }
  // [yolo]: its input gradient was added by the loss.
}

float Engine::forward_backward(const float* images,
                               const std::vector<std::vector<TruthBox>>& truths) {
  for (LayerState& s : layers_) {
    float* d = s.d_output.data();
    const long n = long(s.d_output.size());
#pragma omp parallel for schedule(static) if (n > 100000)
    for (long k = 0; k < n; ++k) d[k] = 0.f;
  }
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  for (size_t i = 0; i < layers_.size(); ++i) {
    const auto start = Clock::now();
    forward_layer(i, images);
    forward_seconds_[i] += since(start);
  }
  yolo_stats_.clear();
  double cost = 0;
  const infer::NetOptions& o = net_.options();
  for (size_t i = 0; i < layers_.size(); ++i)
    if (auto* yolo = dynamic_cast<YoloLayer*>(net_.layers()[i].get())) {
      const auto start = Clock::now();
      float* d_in = input_gradient_of(i, 0);
      yolo_stats_.push_back(
          yolo_loss(*yolo, layers_[i].output.data(), batch_, truths, o.width, o.height, d_in));
      cost += yolo_stats_.back().cost;
      backward_seconds_[i] += since(start);
    }
  for (size_t i = layers_.size(); i-- > 0;) {
    const auto start = Clock::now();
    backward_layer(i, images);
    backward_seconds_[i] += since(start);
  }
  return yolo_stats_.empty() ? 0.f : float(cost / double(yolo_stats_.size()) / batch_);
}

std::vector<Engine::StateTensor> Engine::state_tensors() {
  std::vector<StateTensor> tensors;
  for (size_t i = 0; i < layers_.size(); ++i) {
    auto* conv = dynamic_cast<ConvolutionalLayer*>(net_.layers()[i].get());
    if (!conv) continue;
    LayerState& s = layers_[i];
    tensors.push_back({i, "biases", &conv->biases});
    if (conv->batch_normalize) {
      tensors.push_back({i, "scales", &conv->scales});
      tensors.push_back({i, "rolling_mean", &conv->rolling_mean});
      tensors.push_back({i, "rolling_variance", &conv->rolling_variance});
    }
    tensors.push_back({i, "weights", &conv->weights});
    tensors.push_back({i, "momentum_biases", &s.v_biases});
    if (conv->batch_normalize) tensors.push_back({i, "momentum_scales", &s.v_scales});
    tensors.push_back({i, "momentum_weights", &s.v_weights});
  }
  return tensors;
}

void Engine::update(float rate, int images_per_update) {
  const infer::NetOptions& o = net_.options();
  for (size_t i = 0; i < layers_.size(); ++i) {
    auto* conv = dynamic_cast<ConvolutionalLayer*>(net_.layers()[i].get());
    if (!conv) continue;
    LayerState& s = layers_[i];
    sgd_update(conv->biases, s.d_biases, s.v_biases, rate, o.momentum, 0, images_per_update);
    if (conv->batch_normalize)
      sgd_update(conv->scales, s.d_scales, s.v_scales, rate, o.momentum, 0, images_per_update);
    sgd_update(conv->weights, s.d_weights, s.v_weights, rate, o.momentum, o.decay,
               images_per_update);
    conv->prepare();
  }
}

}  // namespace xyolo::train
