// A Darknet network built from its cfg: the [net] options, the layers in order, and the output
// buffers of every layer, planned once.
//
//   Network net = Network::from_cfg_file("model.cfg");
//   net.load_weights("model.weights");
//   const float* out = net.forward(chw_input);  // 3 x height x width floats in [0, 1]
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "xyolo/infer/cfg.h"
#include "xyolo/infer/layer.h"
#include "xyolo/infer/weights.h"

namespace xyolo::infer {

// [net] with Darknet's defaults. Training keys are kept for the trainer.
struct NetOptions {
  int width = 0, height = 0, channels = 0;
  bool letter_box = false;  // AlexeyAB's key: absent means stretch resize
  int batch = 1, subdivisions = 1;
  float learning_rate = .001f, momentum = .9f, decay = .0001f;
  int burn_in = 0, max_batches = 0;
  float power = 4;
  std::string policy = "constant";
  std::vector<int> steps;
  std::vector<float> scales;
  float angle = 0, saturation = 1, exposure = 1, hue = 0;
  int flip = 1;
  bool mosaic = false;   // AlexeyAB's key: half the training batches are mosaics of four images
  int resize_step = 32;  // AlexeyAB's key: multi-scale training's sizes are multiples of this
};

// The memory a network may plan for: the machine's physical memory (0 where it cannot be read).
size_t machine_memory_bytes();

class Network {
 public:
  // Refuses, naming the layer's line, a cfg whose outputs and parameters would need more than
  // memory_limit bytes (0: machine_memory_bytes()), before allocating them.
  static Network from_cfg(const Cfg& cfg, size_t memory_limit = 0);
  static Network from_cfg_file(const std::string& path, size_t memory_limit = 0);

  // Reads a .weights file; throws ModelError naming the cfg line where it runs short, or the cfg
  // when bytes are left over.
  void load_weights(const std::string& path);
  // Writes the parameters with the header read (or a fresh 0.2.0 header), through a temporary file.
  void save_weights(const std::string& path) const;

  // Runs every layer on one image: 3 x height x width floats (RGB planes in [0, 1]).
  void forward(const float* input);
  // The same, adding each layer's wall time in seconds to seconds[layer] (for `xyolo bench
  // --layers`).
  void forward_timed(const float* input, std::vector<double>& seconds);
  const float* output(size_t layer) const { return outputs_[layer].data(); }

  // The same parameters on another input size (AlexeyAB's multi-scale training): every layer's
  // shapes are planned again and the output buffers resized; the parameters are kept. Throws
  // ModelError naming the first layer the size does not fit (a [route] joining two sizes, or the
  // memory limit from_cfg was given), and then leaves the network at its old size.
  void resize(int width, int height);

  const NetOptions& options() const { return options_; }
  Shape input_shape() const { return {options_.channels, options_.height, options_.width}; }
  const std::vector<std::unique_ptr<Layer>>& layers() const { return layers_; }
  std::vector<std::unique_ptr<Layer>>& layers() { return layers_; }
  WeightsHeader& header() { return header_; }
  const std::string& cfg_file() const { return cfg_file_; }

 private:
  NetOptions options_;
  std::vector<std::unique_ptr<Layer>> layers_;
  std::vector<std::vector<float>> outputs_;  // one buffer per layer, sized at planning
  std::vector<const float*> layer_inputs_;   // the layer's sources, for forward
  const std::vector<const float*>& inputs_of(size_t layer, const float* input);
  // Plans a layer's shapes from its sources' (the layers before it, or the input) and adds its
  // outputs and parameters to bytes; throws ModelError at the layer that crosses memory_limit_.
  void plan_layer(Layer& layer, double& bytes) const;
  size_t memory_limit_ = 0;  // 0: none (where the machine's memory cannot be read)
  bool limit_is_the_machines_ = true;
  WeightsHeader header_;
  std::string cfg_file_;
};

}  // namespace xyolo::infer
