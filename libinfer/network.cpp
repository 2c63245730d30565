#include "xyolo/infer/network.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#if __has_include(<unistd.h>)
#include <unistd.h>
#endif

#include "xyolo/infer/error.h"

namespace xyolo::infer {
namespace {

NetOptions parse_net(const CfgSection& s) {
  NetOptions o;
  o.width = s.get_int("width", 0);
  o.height = s.get_int("height", 0);
  o.channels = s.get_int("channels", 0);
  o.letter_box = s.get_int("letter_box", 0) != 0;
  o.batch = s.get_int("batch", 1);
  o.subdivisions = s.get_int("subdivisions", 1);
  o.learning_rate = s.get_float("learning_rate", .001f);
  o.momentum = s.get_float("momentum", .9f);
  o.decay = s.get_float("decay", .0001f);
  o.burn_in = s.get_int("burn_in", 0);
  o.max_batches = s.get_int("max_batches", 0);
  o.power = s.get_float("power", 4);
  o.policy = s.get_string("policy", "constant");
  o.steps = s.get_ints("steps");
  o.scales = s.get_floats("scales");
  o.angle = s.get_float("angle", 0);
  o.saturation = s.get_float("saturation", 1);
  o.exposure = s.get_float("exposure", 1);
  o.hue = s.get_float("hue", 0);
  o.flip = s.get_int("flip", 1);
  o.mosaic = s.get_int("mosaic", 0) != 0;
  o.resize_step = s.get_int("resize_step", 32);
  if (o.resize_step < 1) s.fail("resize_step must be positive");
  if (o.width < 1 || o.height < 1 || o.channels < 1) s.fail("needs width, height and channels");
  if (o.channels != 3)
    s.fail("channels=" + std::to_string(o.channels) + ": only 3-channel (RGB) input is supported");
  if (o.policy == "steps" && o.steps.size() != o.scales.size())
    s.fail("policy=steps needs as many scales as steps");
  s.check_all_used();
  return o;
}

}  // namespace

size_t machine_memory_bytes() {
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGESIZE)  // POSIX; elsewhere no limit
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0) return size_t(pages) * size_t(page);
#endif
  return 0;
}

namespace {

std::string bytes_text(double bytes) {
  char text[32];
  if (bytes >= double(1 << 30))
    std::snprintf(text, sizeof text, "%.1f GiB", bytes / double(1 << 30));
  else if (bytes >= double(1 << 20))
    std::snprintf(text, sizeof text, "%.1f MiB", bytes / double(1 << 20));
  else
    std::snprintf(text, sizeof text, "%.0f KiB", bytes / 1024);
  return text;
}

}  // namespace

Network Network::from_cfg(const Cfg& cfg, size_t memory_limit) {
  Network net;
  net.limit_is_the_machines_ = memory_limit == 0;
  net.memory_limit_ = memory_limit ? memory_limit : machine_memory_bytes();
  net.cfg_file_ = cfg.file;
  if (cfg.sections.empty()) throw ModelError(cfg.file, 0, "no [sections]: not a Darknet cfg");
  const CfgSection& first = cfg.sections.front();
  if (first.type != "net" && first.type != "network") first.fail("the first section must be [net]");
  net.options_ = parse_net(first);
  // Every layer is planned, and the memory counted, before any layer allocates: a cfg too large
  // for the machine is refused at the layer that crosses the limit, not by the kernel's OOM killer.
  double bytes = 0;
  for (size_t i = 1; i < cfg.sections.size(); ++i) {
    std::unique_ptr<Layer> layer = make_layer(cfg.sections[i], int(i) - 1);
    layer->in_shapes.resize(layer->sources.size());
    net.plan_layer(*layer, bytes);
    net.layers_.push_back(std::move(layer));
  }
  if (net.layers_.empty()) first.fail("the cfg has no layers");
  size_t most_sources = 0;
  for (const auto& layer : net.layers_) {
    layer->allocate();
    net.outputs_.emplace_back(layer->out_shape.size());
    most_sources = std::max(most_sources, layer->sources.size());
  }
  net.layer_inputs_.reserve(most_sources);
  return net;
}

void Network::plan_layer(Layer& layer, double& bytes) const {
  for (size_t k = 0; k < layer.sources.size(); ++k) {
    const int source = layer.sources[k];
    layer.in_shapes[k] = source < 0 ? input_shape() : layers_[size_t(source)]->out_shape;
  }
  layer.plan(layer.in_shapes);
  bytes += sizeof(float) * (double(layer.out_shape.size()) + double(layer.parameter_count()));
  if (memory_limit_ && bytes > double(memory_limit_))
    throw ModelError(cfg_file_, layer.cfg_line,
                     "[" + std::string(layer.type()) +
                         "]: the network's outputs and parameters up to this layer need " +
                         bytes_text(bytes) + ", more than " +
                         (limit_is_the_machines_
                              ? "the " + bytes_text(double(memory_limit_)) + " this machine has"
                              : "the limit of " + bytes_text(double(memory_limit_))));
}

void Network::resize(int width, int height) {
  if (width < 1 || height < 1)
    throw ModelError(cfg_file_, 0,
                     "cannot resize to " + std::to_string(width) + "x" + std::to_string(height));
  const int old_width = options_.width, old_height = options_.height;
  const auto plan_all = [this] {
    double bytes = 0;
    for (auto& layer : layers_) plan_layer(*layer, bytes);
  };
  options_.width = width, options_.height = height;
  try {
    plan_all();
  } catch (const ModelError&) {  // refused: the network stays as it was, at its old size
    options_.width = old_width, options_.height = old_height;
    plan_all();
    throw;
  }
  for (size_t i = 0; i < layers_.size(); ++i) outputs_[i].resize(layers_[i]->out_shape.size());
}

Network Network::from_cfg_file(const std::string& path, size_t memory_limit) {
  return from_cfg(read_cfg_file(path), memory_limit);
}

namespace {

// A weights file that cannot be this cfg's, refused before any layer is read: how many floats it
// holds against how many the cfg needs, and where it would run out. Where the file's size cannot
// be known (a pipe), WeightsReader::read and finish find the mismatch instead.
void check_weights_size(const WeightsReader& reader,
                        const std::vector<std::unique_ptr<Layer>>& layers, const std::string& cfg) {
  uint64_t needed = 0;
  for (const auto& layer : layers) needed += layer->parameter_count();
  if (reader.bytes_after_header() < 0) return;  // unknown: the reader checks as it reads
  const uint64_t bytes = uint64_t(reader.bytes_after_header()), held = bytes / sizeof(float);
  if (bytes == needed * sizeof(float)) return;
  std::string where;
  uint64_t so_far = 0;
  for (const auto& layer : layers) {
    so_far += layer->parameter_count();
    if (so_far > held) {
      where = "; it runs out in the [" + std::string(layer->type()) + "] at line " +
              std::to_string(layer->cfg_line);
      break;
    }
  }
  const std::string odd =
      bytes % sizeof(float) ? " and " + std::to_string(bytes % sizeof(float)) + " stray bytes" : "";
  throw ModelError(cfg, 0,
                   "weights file " + reader.path() + " holds " + std::to_string(held) + " floats" +
                       odd + " after its header, the cfg needs " + std::to_string(needed) + " (" +
                       (held < needed   ? std::to_string(needed - held) + " too few"
                        : held > needed ? std::to_string(held - needed) + " too many"
                                        : "the floats fit, the stray bytes do not") +
                       where + "): a cfg/weights mismatch");
}

}  // namespace

void Network::load_weights(const std::string& path) {
  WeightsReader reader(path);
  check_weights_size(reader, layers_, cfg_file_);
  header_ = reader.header();
  for (auto& layer : layers_) layer->load(reader);
  reader.finish(cfg_file_);
}

void Network::save_weights(const std::string& path) const {
  WeightsWriter writer(path, header_);
  for (const auto& layer : layers_) layer->save(writer);
  writer.commit();
}

const std::vector<const float*>& Network::inputs_of(size_t layer, const float* input) {
  layer_inputs_.clear();  // reserved at planning: a frame allocates nothing
  for (int source : layers_[layer]->sources)
    layer_inputs_.push_back(source < 0 ? input : outputs_[source].data());
  return layer_inputs_;
}

void Network::forward(const float* input) {
  for (size_t i = 0; i < layers_.size(); ++i)
    layers_[i]->forward(inputs_of(i, input), outputs_[i].data());
}

void Network::forward_timed(const float* input, std::vector<double>& seconds) {
  seconds.resize(layers_.size(), 0.0);
  for (size_t i = 0; i < layers_.size(); ++i) {
    const auto& inputs = inputs_of(i, input);
    const auto start = std::chrono::steady_clock::now();
    layers_[i]->forward(inputs, outputs_[i].data());
    seconds[i] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

}  // namespace xyolo::infer
