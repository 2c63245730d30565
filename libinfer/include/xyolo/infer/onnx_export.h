// A Darknet network as an ONNX graph that OpenCV DNN, OpenVINO and TensorRT run as we do, XNOR
// layers included (OpenCV's Darknet importer ignores xnor=1 and gives wrong detections).
//
//   Network net = Network::from_cfg_file("model.cfg");
//   net.load_weights("model.weights");
//   OnnxGraph graph = export_onnx(net, "model.onnx", {});
//
// This part of libinfer is built only where Debian's libonnx-dev (and protobuf) are found: the
// runtime itself still builds with nothing but a compiler. Each layer becomes:
//   [convolutional]  Conv with batch-norm folded in (y = conv(x) * scale + shift), then
//                    LeakyRelu(0.1) or Sigmoid; with xnor=1 the input is first binarised as
//                    2 * Sign(Relu(x)) - 1 (Darknet's x > 0 ? 1 : -1, exact at 0, where ONNX's
//                    Sign alone gives 0) and the weights are sign(w) * mean|w| per filter; Conv's
//                    zero padding is what Darknet's training computes;
//   [maxpool]        MaxPool with Darknet's padding: padding / 2 before, the rest after;
//   [upsample]       nearest Resize (asymmetric, floor), times `scale` when it is not 1;
//   [route]          Concat over channels (a single source is the same tensor);
//   [yolo]           the layer's output as Darknet's: logistic on x, y, objectness and classes,
//                    w and h raw. Output `yolo_L` (L: the layer's index), shape 1 x A(5+C) x H x W.
// With `decode`, the heads give way to one output `detections`, 1 x K x (4 + C) over the K
// candidates of all heads (head by head, then anchor by anchor, then row-major cells): x1, y1, x2,
// y2 in the input's pixels, then each class's confidence (objectness x class probability, as
// Darknet's detections hold it, before any threshold).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xyolo/infer/network.h"

namespace xyolo::infer {

// ONNX opset 11: OpenCV 4.6's importer reads it (the tests run every kind of export through it), and
// IR version 6, its own, so that older runtimes read the file too.
constexpr int kOnnxOpset = 11;

struct OnnxOptions {
  bool decode = false;           // one `detections` output instead of the raw [yolo] heads
  std::string producer_version;  // written into the file's producer_version
};

struct OnnxTensor {
  std::string name;
  std::vector<int64_t> shape;
  std::string layout;  // what the axes hold, e.g. "1 x A(5+C) x H x W: per anchor x, y, w, h, ..."
};

struct OnnxGraph {
  int opset = kOnnxOpset;
  OnnxTensor input;
  std::vector<OnnxTensor> outputs;
};

// Builds the graph of `net` (its weights loaded), checks it with onnx's checker (shape inference
// included) and writes it to `path` through a temporary file. Throws ModelError naming the cfg
// line of a layer ONNX cannot express, or the file it could not write.
OnnxGraph export_onnx(const Network& net, const std::string& path, const OnnxOptions& options);

}  // namespace xyolo::infer
