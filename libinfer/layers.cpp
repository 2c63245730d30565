#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#include "xyolo/infer/error.h"
#include "xyolo/infer/kernels.h"
#include "xyolo/infer/layer.h"
#include "xyolo/infer/weights.h"

namespace xyolo::infer {
namespace {

Activation parse_activation(const CfgSection& s) {
  const std::string name = s.get_string("activation", "logistic");  // Darknet's default
  if (name == "linear") return Activation::kLinear;
  if (name == "leaky") return Activation::kLeaky;
  if (name == "logistic") return Activation::kLogistic;
  s.fail("activation=" + name + " is not supported (linear, leaky, logistic)");
}

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::kLinear:
      return "linear";
    case Activation::kLeaky:
      return "leaky";
    default:
      return "logistic";
  }
}

float logistic(float x) {
  return 1.f / (1.f + std::exp(-x));
}

void expect_one_input(const Layer& layer, const std::vector<Shape>& inputs) {
  if (inputs.size() != 1 || inputs[0].size() == 0)
    throw ModelError(layer.cfg_file, layer.cfg_line,
                     std::string("[") + layer.type() + "] has no input");
}

std::string shape_text(Shape s) {
  return std::to_string(s.w) + "x" + std::to_string(s.h) + "x" + std::to_string(s.c);
}

// A layer's output shape from sizes computed in 64 bits, so that no cfg value can overflow them:
// refused, naming the layer's line, when a side is below 1 or the output past 2^31 values.
Shape output_shape(const Layer& layer, int64_t c, int64_t h, int64_t w) {
  constexpr int64_t kMaxValues = int64_t(1) << 31;
  if (c < 1 || h < 1 || w < 1 || c > kMaxValues / h / w)
    throw ModelError(layer.cfg_file, layer.cfg_line,
                     std::string("[") + layer.type() + "] would output " + std::to_string(w) + "x" +
                         std::to_string(h) + "x" + std::to_string(c) +
                         ": every side must be at least 1, and the whole at most 2^31 values");
  return {int(c), int(h), int(w)};
}

}  // namespace

// ---- convolutional ----

ConvolutionalLayer::ConvolutionalLayer(const CfgSection& s) {
  filters = s.get_int("filters", 1);
  size = s.get_int("size", 1);
  stride = s.get_int("stride", 1);
  padding = s.get_int("padding", 0);
  if (s.get_int("pad", 0)) padding = size / 2;
  batch_normalize = s.get_int("batch_normalize", 0) != 0;
  xnor = s.get_int("xnor", 0) != 0;
  activation = parse_activation(s);
  if (s.get_int("groups", 1) != 1) s.fail("groups other than 1 are not supported");
  if (s.get_int("binary", 0))
    s.fail("binary=1 is not supported (Darknet ignores it on the CPU); use xnor=1");
  if (s.get_int("flipped", 0)) s.fail("flipped=1 is not supported");
  if (s.get_int("dilation", 1) != 1) s.fail("dilation is not supported");
  if (filters < 1 || size < 1 || stride < 1 || padding < 0)
    s.fail("filters, size and stride must be positive");
}

void ConvolutionalLayer::plan(const std::vector<Shape>& inputs) {
  expect_one_input(*this, inputs);
  const Shape in = inputs[0];
  const int64_t h = (int64_t(in.h) + 2 * int64_t(padding) - size) / stride + 1,
                w = (int64_t(in.w) + 2 * int64_t(padding) - size) / stride + 1;
  if (h < 1 || w < 1)
    throw ModelError(cfg_file, cfg_line,
                     "[convolutional] " + std::to_string(size) + "x" + std::to_string(size) +
                         " does not fit its " + shape_text(in) + " input");
  out_shape = output_shape(*this, filters, h, w);
  if (double(filters) * in.c * size * size >= double(int64_t(1) << 40))
    throw ModelError(cfg_file, cfg_line,
                     "[convolutional] " + std::to_string(filters) + " filters of " +
                         std::to_string(size) + "x" + std::to_string(size) + "x" +
                         std::to_string(in.c) + " are too many weights to count");
  in_channels = in.c;
  words = (in.c + 63) / 64;
}

void ConvolutionalLayer::allocate() {
  biases.assign(filters, 0.f);
  scales.assign(batch_normalize ? filters : 0, 1.f);
  rolling_mean.assign(batch_normalize ? filters : 0, 0.f);
  rolling_variance.assign(batch_normalize ? filters : 0, 1.f);
  weights.assign(size_t(filters) * in_channels * size * size, 0.f);
  prepare();
}

size_t ConvolutionalLayer::parameter_count() const {
  return size_t(filters) * (batch_normalize ? 4 : 1) +
         size_t(filters) * size_t(in_channels) * size_t(size) * size_t(size);
}

void ConvolutionalLayer::load(WeightsReader& r) {
  r.read(biases, filters, "biases", cfg_file, cfg_line);
  if (batch_normalize) {
    r.read(scales, filters, "batch-norm scales", cfg_file, cfg_line);
    r.read(rolling_mean, filters, "rolling means", cfg_file, cfg_line);
    r.read(rolling_variance, filters, "rolling variances", cfg_file, cfg_line);
  }
  r.read(weights, weights.size(), "weights", cfg_file, cfg_line);
  prepare();
}

void ConvolutionalLayer::save(WeightsWriter& w) const {
  w.write(biases);
  if (batch_normalize) {
    w.write(scales);
    w.write(rolling_mean);
    w.write(rolling_variance);
  }
  w.write(weights);
}

// The float layers kernels::conv2d_stride1_fused takes (when the fast kernels run).
static bool runs_fused(const ConvolutionalLayer& l) {
  return !l.xnor && l.stride == 1 && (l.size == 1 || l.size == 3) &&
         l.activation != Activation::kLogistic;
}

void ConvolutionalLayer::prepare() {
  // Darknet: (conv - mean) / (sqrt(var) + .000001f) * scale + bias, else conv + bias.
  fused_scale.assign(filters, 1.f);
  fused_shift.assign(biases.begin(), biases.end());
  const size_t per_filter = weights.size() / size_t(filters);
  for (int f = 0; f < filters; ++f) {
    if (batch_normalize) {
      fused_scale[f] = scales[f] / (std::sqrt(rolling_variance[f]) + .000001f);
      fused_shift[f] = biases[f] - rolling_mean[f] * fused_scale[f];
    }
    if (xnor) {  // binarize_weights: mean |w| over the filter
      double total = 0;
      for (size_t k = 0; k < per_filter; ++k) total += std::fabs(weights[f * per_filter + k]);
      fused_scale[f] *= float(total / double(per_filter));
    }
  }
  const int channels = int(per_filter / size_t(size * size));
  filter_major.clear();
  if (runs_fused(*this) && filters >= kernels::kFilterBlock)
    kernels::pack_filter_major(weights.data(), filters, channels, size, filter_major);
  if (!xnor) return;
  sign_bits.assign(size_t(filters) * size * size * words, 0);
  for (int f = 0; f < filters; ++f)
    for (int c = 0; c < channels; ++c)
      for (int t = 0; t < size * size; ++t)
        if (weights[(size_t(f) * channels + c) * size * size + t] > 0)
          sign_bits[(size_t(f) * size * size + t) * words + c / 64] |= uint64_t(1) << (c % 64);
}

void ConvolutionalLayer::forward(const std::vector<const float*>& in, float* out) const {
  const Shape s = in_shapes[0];
  if (xnor) {
    packed_.resize(size_t(s.h) * s.w * words);  // pack_signs clears it
    kernels::pack_signs(in[0], s, words, packed_.data());
    kernels::xnor_conv2d(packed_.data(), s, sign_bits.data(), filters, size, stride, padding, words,
                         out, out_shape);
  } else if (runs_fused(*this) && kernels::fast_kernels()) {
    kernels::conv2d_stride1_fused(
        in[0], s, weights.data(), filters, size, padding, fused_scale.data(), fused_shift.data(),
        activation, out, out_shape, scratch_, filter_major.empty() ? nullptr : filter_major.data());
    return;
  } else {
    kernels::conv2d(in[0], s, weights.data(), filters, size, stride, padding, out, out_shape,
                    scratch_);
  }
  const size_t spatial = size_t(out_shape.h) * out_shape.w;
  for (int f = 0; f < filters; ++f) {
    float* plane = out + f * spatial;
    const float a = fused_scale[f], b = fused_shift[f];
    for (size_t p = 0; p < spatial; ++p) {
      const float v = plane[p] * a + b;
      plane[p] = activation == Activation::kLeaky      ? (v > 0 ? v : .1f * v)
                 : activation == Activation::kLogistic ? logistic(v)
                                                       : v;
    }
  }
}

double ConvolutionalLayer::float_ops() const {
  return xnor ? 0 : 2.0 * double(weights.size()) * out_shape.h * out_shape.w;
}

double ConvolutionalLayer::binary_ops() const {
  return xnor ? 2.0 * double(weights.size()) * out_shape.h * out_shape.w : 0;
}

std::string ConvolutionalLayer::summary() const {
  return std::string(xnor ? "xnor " : "conv ") + std::to_string(filters) + " " +
         std::to_string(size) + "x" + std::to_string(size) + "/" + std::to_string(stride) +
         (batch_normalize ? " bn " : " ") + activation_name(activation);
}

// ---- maxpool ----

MaxpoolLayer::MaxpoolLayer(const CfgSection& s) {
  stride = s.get_int("stride", 1);
  size = s.get_int("size", stride);
  padding = s.get_int("padding", size - 1);
  if (size < 1 || stride < 1 || padding < 0) s.fail("size and stride must be positive");
}

void MaxpoolLayer::plan(const std::vector<Shape>& inputs) {
  expect_one_input(*this, inputs);
  const Shape in = inputs[0];
  out_shape = output_shape(*this, in.c, (int64_t(in.h) + padding - size) / stride + 1,
                           (int64_t(in.w) + padding - size) / stride + 1);
}

namespace {

// 2x2/2 windows that all lie inside the input (even sides): four taps, no checks. The baseline's
// vectorised loop: an AVX-512 clone of it took layers 1-5 25-30% longer (docs/benchmarks.md).
void max_pool_2x2_stride2(const float* in, Shape s, Shape o, float* out) {
  for (int c = 0; c < o.c; ++c)
    for (int y = 0; y < o.h; ++y) {
      const float* top = in + (size_t(c) * s.h + 2 * y) * s.w;
      const float* bottom = top + s.w;
      float* dst = out + (size_t(c) * o.h + y) * o.w;
      for (int x = 0; x < o.w; ++x)
        dst[x] = std::max(std::max(top[2 * x], top[2 * x + 1]),
                          std::max(bottom[2 * x], bottom[2 * x + 1]));
    }
}

// 2x2/1 with Darknet's padding of 1 (the map keeps its size): the window of the last row and
// column hangs over the edge, where its taps are -inf, so there the row or column alone counts.
// The generic loop below, with a bounds check per tap, took 9x as long on xyolo's layer 11 (0.038
// against 0.004 ms at 384x512, `xyolo bench --layers`).
#if defined(__x86_64__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void max_pool_2x2_stride1(const float* in, Shape s, float* out) {
  for (int c = 0; c < s.c; ++c)
    for (int y = 0; y < s.h; ++y) {
      const float* top = in + (size_t(c) * s.h + y) * s.w;
      const float* bottom = y + 1 < s.h ? top + s.w : top;
      float* dst = out + (size_t(c) * s.h + y) * s.w;
      for (int x = 0; x + 1 < s.w; ++x)
        dst[x] = std::max(std::max(top[x], top[x + 1]), std::max(bottom[x], bottom[x + 1]));
      dst[s.w - 1] = std::max(top[s.w - 1], bottom[s.w - 1]);
    }
}

}  // namespace

void MaxpoolLayer::forward(const std::vector<const float*>& in, float* out) const {
  const Shape s = in_shapes[0], o = out_shape;
  if (size == 2 && stride == 2 && s.h == 2 * o.h && s.w == 2 * o.w)
    return max_pool_2x2_stride2(in[0], s, o, out);
  if (size == 2 && stride == 1 && padding == 1) return max_pool_2x2_stride1(in[0], s, out);
  const int offset = -padding / 2;
  for (int c = 0; c < o.c; ++c)
    for (int y = 0; y < o.h; ++y)
      for (int x = 0; x < o.w; ++x) {
        float best = -FLT_MAX;
        for (int i = 0; i < size; ++i) {
          const int iy = offset + y * stride + i;
          if (iy < 0 || iy >= s.h) continue;
          for (int j = 0; j < size; ++j) {
            const int ix = offset + x * stride + j;
            if (ix >= 0 && ix < s.w)
              best = std::max(best, in[0][(size_t(c) * s.h + iy) * s.w + ix]);
          }
        }
        out[(size_t(c) * o.h + y) * o.w + x] = best;
      }
}

std::string MaxpoolLayer::summary() const {
  return "max " + std::to_string(size) + "x" + std::to_string(size) + "/" + std::to_string(stride);
}

// ---- upsample ----

UpsampleLayer::UpsampleLayer(const CfgSection& s) {
  stride = s.get_int("stride", 2);
  scale = s.get_float("scale", 1);
  if (stride < 1) s.fail("stride must be a positive integer (downsampling is not supported)");
}

void UpsampleLayer::plan(const std::vector<Shape>& inputs) {
  expect_one_input(*this, inputs);
  out_shape = output_shape(*this, inputs[0].c, int64_t(inputs[0].h) * stride,
                           int64_t(inputs[0].w) * stride);
}

// A row at a time: each input row is widened once, and the stride - 1 rows under it are copies.
// It replaced a loop that divided both coordinates for every output value: 10x slower at x2
// (0.021 against 0.002 ms for xyolo's layer 19 at 384x512).
void UpsampleLayer::forward(const std::vector<const float*>& in, float* out) const {
  const Shape s = in_shapes[0], o = out_shape;
  for (int c = 0; c < s.c; ++c)
    for (int y = 0; y < s.h; ++y) {
      const float* src = in[0] + (size_t(c) * s.h + y) * s.w;
      float* dst = out + (size_t(c) * o.h + size_t(y) * stride) * o.w;
      if (stride == 2)  // the common case, written out so that it vectorises
        for (int x = 0; x < s.w; ++x) dst[2 * x] = dst[2 * x + 1] = scale * src[x];
      else
        for (int x = 0; x < o.w; ++x) dst[x] = scale * src[x / stride];
      for (int k = 1; k < stride; ++k) std::memcpy(dst + size_t(k) * o.w, dst, sizeof(float) * o.w);
    }
}

std::string UpsampleLayer::summary() const {
  return "upsample x" + std::to_string(stride);
}

// ---- route ----

RouteLayer::RouteLayer(const CfgSection& s, int index) {
  const std::vector<int> layers = s.get_ints("layers");
  if (layers.empty()) s.fail("needs layers=");
  for (int l : layers) {
    const int source = l < 0 ? index + l : l;
    if (source < 0 || source >= index)
      s.fail("layer " + std::to_string(l) + " is not an earlier layer (this is layer " +
             std::to_string(index) + ")");
    sources.push_back(source);
  }
  groups = s.get_int("groups", 1);
  group_id = s.get_int("group_id", 0);
  if (groups < 1) s.fail("groups must be at least 1");
  if (group_id < 0 || group_id >= groups)
    s.fail("group_id=" + std::to_string(group_id) + " must lie in 0 .. " +
           std::to_string(groups - 1) + " (groups=" + std::to_string(groups) + ")");
}

void RouteLayer::plan(const std::vector<Shape>& inputs) {
  int64_t channels = 0;
  for (const Shape& s : inputs) {
    if (s.h != inputs[0].h || s.w != inputs[0].w)
      throw ModelError(cfg_file, cfg_line,
                       "[route] joins " + shape_text(inputs[0]) + " and " + shape_text(s) +
                           ": widths and heights must match");
    if (s.c % groups != 0)
      throw ModelError(cfg_file, cfg_line,
                       "[route] groups=" + std::to_string(groups) + " does not divide the " +
                           std::to_string(s.c) + " channels of " + shape_text(s));
    channels += s.c / groups;
  }
  out_shape = output_shape(*this, channels, inputs[0].h, inputs[0].w);
}

void RouteLayer::forward(const std::vector<const float*>& in, float* out) const {
  for (size_t k = 0; k < in.size(); ++k) {  // channels are planes: a slice of them is contiguous
    const size_t part = in_shapes[k].size() / size_t(groups);
    std::memcpy(out, in[k] + part * size_t(group_id), sizeof(float) * part);
    out += part;
  }
}

std::string RouteLayer::summary() const {
  std::string text = "route";
  for (int s : sources) text += " " + std::to_string(s);
  if (groups > 1) text += " part " + std::to_string(group_id + 1) + "/" + std::to_string(groups);
  return text;
}

// ---- yolo ----

YoloLayer::YoloLayer(const CfgSection& s) {
  classes = s.get_int("classes", 20);
  total = s.get_int("num", 1);
  mask = s.get_ints("mask");
  anchors = s.get_floats("anchors");
  jitter = s.get_float("jitter", .2f);
  ignore_thresh = s.get_float("ignore_thresh", .5f);
  truth_thresh = s.get_float("truth_thresh", 1);
  random = s.get_float("random", 0);
  if (!(random >= 0)) s.fail("random must be 0 or positive");
  scale_x_y = s.get_float("scale_x_y", 1);
  iou_thresh = s.get_float("iou_thresh", 1);
  const std::string loss = s.get_string("iou_loss", "mse");
  const std::pair<const char*, IouLoss> losses[] = {{"mse", IouLoss::mse},
                                                    {"iou", IouLoss::iou},
                                                    {"giou", IouLoss::giou},
                                                    {"diou", IouLoss::diou},
                                                    {"ciou", IouLoss::ciou}};
  const auto known = std::find_if(std::begin(losses), std::end(losses),
                                  [&](const auto& entry) { return loss == entry.first; });
  if (known == std::end(losses))
    s.fail("iou_loss=" + loss + " is not one of mse, iou, giou, diou, ciou");
  iou_loss = known->second;
  iou_normalizer = s.get_float("iou_normalizer", iou_loss == IouLoss::mse ? 1 : .75f);
  obj_normalizer = s.get_float("obj_normalizer", 1);
  cls_normalizer = s.get_float("cls_normalizer", 1);
  max_delta = s.get_float("max_delta", max_delta);
  if (!(scale_x_y >= 1)) s.fail("scale_x_y must be at least 1");
  if (!(max_delta > 0)) s.fail("max_delta must be positive");
  const std::string nms = s.get_string("nms_kind", "default");
  if (nms != "default" && nms != "greedynms")
    s.fail("nms_kind=" + nms + " is not supported (default and greedynms are)");
  resize = s.get_float("resize", 1);
  if (!(resize > 0)) s.fail("resize must be positive");
  s.ignore({"max", "beta_nms"});
  // Bounded so that the counts below cannot overflow; far above any detector's.
  if (total < 1 || total > 4096) s.fail("num must be 1 to 4096");
  if (classes < 1 || classes > 1 << 20) s.fail("classes must be 1 to 2^20");
  if (mask.empty())
    for (int i = 0; i < total; ++i) mask.push_back(i);
  if (anchors.size() != size_t(2 * total))
    s.fail("anchors has " + std::to_string(anchors.size()) +
           " numbers, num=" + std::to_string(total) + " needs " + std::to_string(2 * total));
  for (int m : mask)
    if (m < 0 || m >= total)
      s.fail("mask index " + std::to_string(m) + " outside 0.." + std::to_string(total - 1));
}

void YoloLayer::plan(const std::vector<Shape>& inputs) {
  expect_one_input(*this, inputs);
  const int64_t expected = int64_t(mask.size()) * (classes + 5);
  if (inputs[0].c != expected)
    throw ModelError(cfg_file, cfg_line,
                     "[yolo] with " + std::to_string(mask.size()) + " masks and " +
                         std::to_string(classes) +
                         " classes needs filters=" + std::to_string(expected) +
                         " in the layer before, which has " + std::to_string(inputs[0].c));
  out_shape = inputs[0];
}

void YoloLayer::forward(const std::vector<const float*>& in, float* out) const {
  const size_t spatial = size_t(out_shape.h) * out_shape.w;
  std::memcpy(out, in[0], sizeof(float) * out_shape.size());
  for (size_t n = 0; n < mask.size(); ++n) {
    float* base = out + n * (classes + 5) * spatial;
    for (int entry = 0; entry < classes + 5; ++entry) {
      if (entry == 2 || entry == 3) continue;  // w, h stay raw
      float* plane = base + entry * spatial;
      kernels::logistic_in_place(plane, spatial);
      if (entry < 2 && scale_x_y != 1)
        for (size_t p = 0; p < spatial; ++p)
          plane[p] = plane[p] * scale_x_y - .5f * (scale_x_y - 1);
    }
  }
}

std::string YoloLayer::summary() const {
  return "yolo " + std::to_string(mask.size()) + " anchors";
}

// ---- factory ----

std::unique_ptr<Layer> make_layer(const CfgSection& s, int index) {
  std::unique_ptr<Layer> layer;
  if (s.type == "convolutional" || s.type == "conv")
    layer = std::make_unique<ConvolutionalLayer>(s);
  else if (s.type == "maxpool" || s.type == "max")
    layer = std::make_unique<MaxpoolLayer>(s);
  else if (s.type == "upsample")
    layer = std::make_unique<UpsampleLayer>(s);
  else if (s.type == "route")
    layer = std::make_unique<RouteLayer>(s, index);
  else if (s.type == "yolo")
    layer = std::make_unique<YoloLayer>(s);
  else
    s.fail("unknown section (known: net, convolutional, maxpool, upsample, route, yolo)");
  if (layer->sources.empty()) layer->sources = {index - 1};
  layer->cfg_line = s.line;
  layer->cfg_file = s.file;
  s.check_all_used();
  return layer;
}

}  // namespace xyolo::infer
