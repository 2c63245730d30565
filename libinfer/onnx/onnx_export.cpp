// The ONNX graph of a Darknet network, written with onnx's protobuf schema (libonnx-dev).
#include "xyolo/infer/onnx_export.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>
#include <onnx/shape_inference/implementation.h>

#include "xyolo/infer/error.h"

namespace xyolo::infer {
namespace {

using Dims = std::vector<int64_t>;

// Nodes and initializers appended to one graph; every tensor gets a unique name from its hint.
class GraphBuilder {
 public:
  explicit GraphBuilder(onnx::GraphProto& graph) : graph_(graph) {}

  std::string constant(const std::string& hint, const Dims& dims,
                       const std::vector<float>& values) {
    onnx::TensorProto& t = *graph_.add_initializer();
    t.set_name(unique(hint));
    t.set_data_type(onnx::TensorProto::FLOAT);
    for (int64_t d : dims) t.add_dims(d);
    t.set_raw_data(values.data(), values.size() * sizeof(float));  // little-endian, as ONNX stores
    return t.name();
  }

  std::string int64s(const std::string& hint, const Dims& values) {
    onnx::TensorProto& t = *graph_.add_initializer();
    t.set_name(unique(hint));
    t.set_data_type(onnx::TensorProto::INT64);
    t.add_dims(int64_t(values.size()));
    for (int64_t v : values) t.add_int64_data(v);
    return t.name();
  }

  std::string scalar(const std::string& hint, float value) { return constant(hint, {}, {value}); }

  // Adds `op` on `inputs` and returns the name of its one output.
  onnx::NodeProto& node(const std::string& op, const std::vector<std::string>& inputs,
                        const std::string& hint) {
    onnx::NodeProto& n = *graph_.add_node();
    n.set_op_type(op);
    n.set_name(unique(hint + "_" + op));
    for (const std::string& i : inputs) n.add_input(i);
    n.add_output(n.name());
    return n;
  }
  std::string apply(const std::string& op, const std::vector<std::string>& inputs,
                    const std::string& hint) {
    return node(op, inputs, hint).output(0);
  }

 private:
  std::string unique(const std::string& hint) {
    const int count = used_[hint]++;
    return count == 0 ? hint : hint + "_" + std::to_string(count);
  }
  onnx::GraphProto& graph_;
  std::map<std::string, int> used_;
};

void set_ints(onnx::NodeProto& n, const std::string& name, const Dims& values) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INTS);
  for (int64_t v : values) a.add_ints(v);
}

void set_float(onnx::NodeProto& n, const std::string& name, float value) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::FLOAT);
  a.set_f(value);
}

void set_string(onnx::NodeProto& n, const std::string& name, const std::string& value) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::STRING);
  a.set_s(value);
}

void set_int(onnx::NodeProto& n, const std::string& name, int64_t value) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INT);
  a.set_i(value);
}

void declare(onnx::ValueInfoProto& info, const OnnxTensor& tensor) {
  info.set_name(tensor.name);
  onnx::TypeProto_Tensor& type = *info.mutable_type()->mutable_tensor_type();
  type.set_elem_type(onnx::TensorProto::FLOAT);
  for (int64_t d : tensor.shape) type.mutable_shape()->add_dim()->set_dim_value(d);
}

Dims nchw(Shape s) {
  return {1, s.c, s.h, s.w};
}

// Darknet's x > 0 ? 1 : -1. Sign alone maps 0 to 0; Relu first sends x <= 0 (-0 included) to 0,
// so Sign gives {0, 1} and 2b - 1 gives {-1, 1}, exactly.
std::string binarise(GraphBuilder& g, const std::string& x, const std::string& hint) {
  const std::string bits = g.apply("Sign", {g.apply("Relu", {x}, hint)}, hint);
  const std::string doubled = g.apply("Mul", {bits, g.scalar(hint + "_two", 2)}, hint);
  return g.apply("Sub", {doubled, g.scalar(hint + "_one", 1)}, hint);
}

std::string convolutional(GraphBuilder& g, const ConvolutionalLayer& l, const std::string& x,
                          const std::string& hint) {
  // The runtime's own folding (prepare()): y = conv(x) * fused_scale + fused_shift, where for
  // XNOR the weights are their signs and fused_scale carries mean|w|.
  const size_t per_filter = l.weights.size() / size_t(l.filters);
  std::vector<float> weights(l.weights.size());
  for (int f = 0; f < l.filters; ++f)
    for (size_t k = 0; k < per_filter; ++k) {
      const float w = l.weights[f * per_filter + k];
      weights[f * per_filter + k] = l.fused_scale[f] * (l.xnor ? (w > 0 ? 1.f : -1.f) : w);
    }
  const std::string input = l.xnor ? binarise(g, x, hint + "_binarise") : x;
  onnx::NodeProto& conv = g.node(
      "Conv",
      {input, g.constant(hint + "_weights", {l.filters, l.in_shapes[0].c, l.size, l.size}, weights),
       g.constant(hint + "_bias", {l.filters}, l.fused_shift)},
      hint);
  set_ints(conv, "kernel_shape", {l.size, l.size});
  set_ints(conv, "strides", {l.stride, l.stride});
  set_ints(conv, "pads", {l.padding, l.padding, l.padding, l.padding});
  switch (l.activation) {
    case Activation::kLeaky: {
      onnx::NodeProto& leaky = g.node("LeakyRelu", {conv.output(0)}, hint);
      set_float(leaky, "alpha", .1f);
      return leaky.output(0);
    }
    case Activation::kLogistic:
      return g.apply("Sigmoid", {conv.output(0)}, hint);
    default:
      return conv.output(0);
  }
}

std::string maxpool(GraphBuilder& g, const MaxpoolLayer& l, const std::string& x,
                    const std::string& hint) {
  // Darknet's windows start at -(padding / 2): that much padding before, the rest after.
  const int before = l.padding / 2, after = l.padding - before;
  onnx::NodeProto& pool = g.node("MaxPool", {x}, hint);
  set_ints(pool, "kernel_shape", {l.size, l.size});
  set_ints(pool, "strides", {l.stride, l.stride});
  set_ints(pool, "pads", {before, before, after, after});
  return pool.output(0);
}

std::string upsample(GraphBuilder& g, const UpsampleLayer& l, const std::string& x,
                     const std::string& hint) {
  // Output pixel (y, x) reads input (y / stride, x / stride): asymmetric coordinates, floor.
  const float s = float(l.stride);
  onnx::NodeProto& resize = g.node(
      "Resize",
      {x, g.constant(hint + "_roi", {0}, {}), g.constant(hint + "_scales", {4}, {1, 1, s, s})},
      hint);
  set_string(resize, "mode", "nearest");
  set_string(resize, "coordinate_transformation_mode", "asymmetric");
  set_string(resize, "nearest_mode", "floor");
  if (l.scale == 1) return resize.output(0);
  return g.apply("Mul", {resize.output(0), g.scalar(hint + "_scale", l.scale)}, hint);
}

// Darknet's [yolo] forward: logistic on every entry but w and h. As y = x * m + sigmoid(x) * (1 -
// m) with m = 1 on the w and h channels: per-channel constants, which every importer reads.
// AlexeyAB's scale_x_y s: the x and y channels' factor is s, and -(s - 1) / 2 is added to them.
std::string yolo_head(GraphBuilder& g, const YoloLayer& l, const std::string& x,
                      const std::string& hint) {
  const int entries = l.classes + 5, channels = int(l.mask.size()) * entries;
  std::vector<float> raw(channels, 0.f), squashed(channels, 1.f), shift(channels, 0.f);
  for (int c = 0; c < channels; ++c) {
    if (c % entries == 2 || c % entries == 3) raw[c] = 1, squashed[c] = 0;
    if (c % entries < 2) squashed[c] = l.scale_x_y, shift[c] = -.5f * (l.scale_x_y - 1);
  }
  const std::string kept = g.apply("Mul", {x, g.constant(hint + "_raw", {1, channels, 1, 1}, raw)},
                                   hint),
                    logistic =
                        g.apply("Mul",
                                {g.apply("Sigmoid", {x}, hint),
                                 g.constant(hint + "_squashed", {1, channels, 1, 1}, squashed)},
                                hint);
  const std::string head = g.apply("Add", {kept, logistic}, hint);
  if (l.scale_x_y == 1) return head;
  return g.apply("Add", {head, g.constant(hint + "_shift", {1, channels, 1, 1}, shift)}, hint);
}

std::string slice(GraphBuilder& g, const std::string& x, int64_t begin, int64_t end, int64_t axis,
                  const std::string& hint) {
  return g.apply("Slice",
                 {x, g.int64s(hint + "_starts", {begin}), g.int64s(hint + "_ends", {end}),
                  g.int64s(hint + "_axes", {axis})},
                 hint);
}

std::string concat(GraphBuilder& g, const std::vector<std::string>& parts, int64_t axis,
                   const std::string& hint) {
  onnx::NodeProto& n = g.node("Concat", parts, hint);
  set_int(n, "axis", axis);
  return n.output(0);
}

// One head's candidates, 1 x (A * H * W) x (4 + C), from its [yolo] output y, as Darknet's
// get_yolo_detections: centre = (cell + sigmoid) / cells, size = exp(t) * anchor, in input pixels.
// Every constant has the full shape of what it meets (no broadcasting between tensors), which
// OpenCV 4.6's importer handles in every case.
std::string decode_head(GraphBuilder& g, const YoloLayer& l, const std::string& y, int net_w,
                        int net_h, const std::string& hint) {
  const int64_t anchors = int64_t(l.mask.size()), entries = l.classes + 5;
  const int64_t cells_w = l.out_shape.w, cells_h = l.out_shape.h, cells = cells_w * cells_h;
  const std::string grid =
      g.apply("Reshape", {y, g.int64s(hint + "_grid_shape", {1, anchors, entries, cells})}, hint);
  const Dims pair_shape = {1, anchors, 2, cells};
  std::vector<float> cell_size(anchors * 2 * cells), offset(cell_size.size()),
      anchor(cell_size.size());
  for (int64_t a = 0; a < anchors; ++a)
    for (int64_t p = 0; p < cells; ++p) {
      const size_t x = (a * 2 + 0) * cells + p, yy = (a * 2 + 1) * cells + p;
      cell_size[x] = float(net_w) / cells_w, cell_size[yy] = float(net_h) / cells_h;
      offset[x] = float(p % cells_w) * cell_size[x],
      offset[yy] = float(p / cells_w) * cell_size[yy];
      anchor[x] = .5f * l.anchors[2 * l.mask[a]], anchor[yy] = .5f * l.anchors[2 * l.mask[a] + 1];
    }
  const std::string centre =
      g.apply("Add",
              {g.apply("Mul",
                       {slice(g, grid, 0, 2, 2, hint + "_xy"),
                        g.constant(hint + "_cell_size", pair_shape, cell_size)},
                       hint),
               g.constant(hint + "_cell_offset", pair_shape, offset)},
              hint);
  const std::string half_size =
      g.apply("Mul",
              {g.apply("Exp", {slice(g, grid, 2, 4, 2, hint + "_wh")}, hint),
               g.constant(hint + "_half_anchor", pair_shape, anchor)},
              hint);
  std::vector<std::string> columns = {g.apply("Sub", {centre, half_size}, hint),
                                      g.apply("Add", {centre, half_size}, hint)};
  const std::string objectness = slice(g, grid, 4, 5, 2, hint + "_objectness");
  for (int k = 0; k < l.classes; ++k)
    columns.push_back(g.apply(
        "Mul", {objectness, slice(g, grid, 5 + k, 6 + k, 2, hint + "_class" + std::to_string(k))},
        hint));
  onnx::NodeProto& transpose = g.node("Transpose", {concat(g, columns, 2, hint)}, hint);
  set_ints(transpose, "perm", {0, 1, 3, 2});
  return g.apply(
      "Reshape",
      {transpose.output(0), g.int64s(hint + "_rows_shape", {1, anchors * cells, 4 + l.classes})},
      hint);
}

std::string yolo_layout(const YoloLayer& l) {
  return "1 x A(5+C) x H x W, A = " + std::to_string(l.mask.size()) +
         " anchors, C = " + std::to_string(l.classes) +
         " classes: per anchor x, y (logistic), w, h (raw), objectness, C class probabilities "
         "(logistic)";
}

void write_atomically(const onnx::ModelProto& model, const std::string& path) {
  const std::string temporary = path + ".tmp-" + std::to_string(getpid());
  bool ok = false;
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    ok = out && model.SerializeToOstream(&out) && out.flush();
  }
  if (!ok || std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw ModelError(path, 0, "cannot write the ONNX file (disk full, or no permission?)");
  }
}

}  // namespace

OnnxGraph export_onnx(const Network& net, const std::string& path, const OnnxOptions& options) {
  onnx::ModelProto model;
  model.set_ir_version(6);  // the IR of opset 11 (ONNX 1.6): what older runtimes read
  model.set_producer_name("xyolo");
  model.set_producer_version(options.producer_version);
  model.set_doc_string("Exported by xyolo from " + net.cfg_file());
  model.add_opset_import()->set_version(kOnnxOpset);
  onnx::GraphProto& graph = *model.mutable_graph();
  graph.set_name("xyolo");
  GraphBuilder g(graph);

  OnnxGraph result;
  result.input = {"input", nchw(net.input_shape()),
                  "1 x 3 x H x W: RGB planes in [0, 1], the image resized to the network's input"};
  declare(*graph.add_input(), result.input);
  const NetOptions& o = net.options();
  std::vector<std::string> tensors;     // each layer's output
  std::vector<std::string> candidates;  // with decode: each head's rows
  int64_t rows = 0, classes = 0;        // and their count and width
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const Layer& layer = *net.layers()[i];
    const std::string hint = "layer" + std::to_string(i);
    std::vector<std::string> in;
    for (int s : layer.sources) in.push_back(s < 0 ? result.input.name : tensors[s]);
    std::string out;
    if (auto* conv = dynamic_cast<const ConvolutionalLayer*>(&layer))
      out = convolutional(g, *conv, in[0], hint);
    else if (auto* pool = dynamic_cast<const MaxpoolLayer*>(&layer))
      out = maxpool(g, *pool, in[0], hint);
    else if (auto* up = dynamic_cast<const UpsampleLayer*>(&layer))
      out = upsample(g, *up, in[0], hint);
    else if (auto* route = dynamic_cast<const RouteLayer*>(&layer)) {
      std::vector<std::string> parts = in;
      if (route->groups > 1)  // each input's group_id-th channel slice (AlexeyAB's groups)
        for (size_t k = 0; k < parts.size(); ++k) {
          const int64_t c = layer.in_shapes[k].c / route->groups;
          parts[k] = slice(g, in[k], c * route->group_id, c * (route->group_id + 1), 1,
                           hint + "_part" + std::to_string(k));
        }
      out = parts.size() == 1 ? parts[0] : concat(g, parts, 1, hint);
    } else if (auto* yolo = dynamic_cast<const YoloLayer*>(&layer)) {
      out = yolo_head(g, *yolo, in[0], hint);
      if (options.decode) {
        candidates.push_back(decode_head(g, *yolo, out, o.width, o.height, hint));
        rows += int64_t(yolo->mask.size()) * yolo->out_shape.h * yolo->out_shape.w;
        classes = yolo->classes;
      } else {
        const std::string name = "yolo_" + std::to_string(i);
        g.node("Identity", {out}, hint).set_output(0, name);
        result.outputs.push_back({name, nchw(layer.out_shape), yolo_layout(*yolo)});
      }
    } else {
      throw ModelError(layer.cfg_file, layer.cfg_line,
                       std::string("[") + layer.type() + "] has no ONNX form in xyolo export");
    }
    tensors.push_back(out);
  }
  if (!candidates.empty()) {
    const std::string all =
        candidates.size() == 1 ? candidates[0] : concat(g, candidates, 1, "detections");
    g.node("Identity", {all}, "detections").set_output(0, "detections");
    result.outputs.push_back(
        {"detections",
         {1, rows, 4 + classes},
         "1 x K x (4 + C): K candidates (head by head, anchor by anchor, row-major cells); x1, y1, "
         "x2, y2 in input pixels, then objectness x class probability for each of the C classes"});
  }
  if (result.outputs.empty())
    throw ModelError(net.cfg_file(), 0, "the network has no [yolo] layer: nothing to export");
  for (const OnnxTensor& t : result.outputs) declare(*graph.add_output(), t);

  try {
    onnx::checker::check_model(model);
    onnx::ModelProto inferred = model;  // strict shape inference: it throws where the declared
    onnx::ShapeInferenceOptions strict{true, 1, false};  // outputs disagree with the graph
    onnx::shape_inference::InferShapes(inferred, onnx::OpSchemaRegistry::Instance(), strict);
  } catch (const std::exception& e) {
    throw ModelError(net.cfg_file(), 0,
                     std::string("the ONNX graph fails onnx's checker: ") + e.what());
  }
  write_atomically(model, path);
  return result;
}

}  // namespace xyolo::infer
