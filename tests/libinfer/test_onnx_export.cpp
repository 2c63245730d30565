// ONNX export against OpenCV DNN's ONNX importer: OpenCV on the exported file gives our runtime's
// [yolo] outputs (float and XNOR networks, exact zeros at XNOR inputs, yolov3-tiny), the decoded
// `detections` equal our decoding, and python3-onnx's checker accepts every file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include <nlohmann/json.hpp>

#include "infer_support.h"
#include "test_support.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/schema.h"
#include "xyolo/infer/detector.h"
#include "xyolo/infer/error.h"
#include "xyolo/infer/onnx_export.h"

namespace fs = std::filesystem;
using namespace xyolo::testing;
using namespace xyolo::infer;

namespace {

Network random_network(const std::string& cfg_text, const TempDir& dir, uint64_t seed) {
  write_text(dir.path() / "model.cfg", cfg_text);
  Network net = Network::from_cfg_file(dir.str("model.cfg"));
  randomize(net, seed);
  return net;
}

std::string example_cfg(const std::string& name) {
  return read_text(fs::path(source_dir()) / "examples" / name);
}

std::vector<size_t> yolo_layers(const Network& net) {
  std::vector<size_t> layers;
  for (size_t i = 0; i < net.layers().size(); ++i)
    if (dynamic_cast<const YoloLayer*>(net.layers()[i].get())) layers.push_back(i);
  return layers;
}

std::vector<cv::Mat> opencv_forward(const std::string& onnx, const Network& net,
                                    const std::vector<float>& image,
                                    const std::vector<std::string>& outputs) {
  cv::dnn::Net cv_net = cv::dnn::readNetFromONNX(onnx);
  cv_net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  const int shape[] = {1, 3, net.options().height, net.options().width};
  cv_net.setInput(cv::Mat(4, shape, CV_32F, const_cast<float*>(image.data())));
  std::vector<cv::Mat> results;
  cv_net.forward(results, outputs);
  return results;
}

// Our forward and OpenCV's on the exported file: every [yolo] output within abs 1e-5 + rel 1e-4.
void expect_heads_match(Network& net, const std::vector<float>& image, const std::string& onnx) {
  const OnnxGraph graph = export_onnx(net, onnx, {});
  net.forward(image.data());
  const std::vector<size_t> heads = yolo_layers(net);
  ASSERT_EQ(graph.outputs.size(), heads.size());
  std::vector<std::string> names;
  for (const OnnxTensor& t : graph.outputs) names.push_back(t.name);
  const std::vector<cv::Mat> theirs = opencv_forward(onnx, net, image, names);
  ASSERT_EQ(theirs.size(), heads.size());
  for (size_t k = 0; k < heads.size(); ++k) {
    const Layer& layer = *net.layers()[heads[k]];
    EXPECT_EQ(names[k], "yolo_" + std::to_string(heads[k]));
    ASSERT_EQ(theirs[k].total(), layer.out_shape.size()) << names[k];
    const Mismatch m =
        compare(net.output(heads[k]), theirs[k].ptr<float>(), theirs[k].total(), 1e-5, 1e-4);
    EXPECT_LE(m.worst, 1.0) << names[k] << ": at " << m.index << " ours " << m.ours << " opencv "
                            << m.reference;
  }
}

// Zeroes half the filters (scale and bias 0: output exactly 0) of the convolution that feeds
// each XNOR layer, through a max-pool where there is one, so that its input holds exact zeros.
void zero_xnor_inputs(Network& net) {
  auto& layers = net.layers();
  for (auto& layer : layers) {
    auto* xnor = dynamic_cast<ConvolutionalLayer*>(layer.get());
    if (!xnor || !xnor->xnor || xnor->sources[0] < 0) continue;
    int source = xnor->sources[0];
    if (dynamic_cast<MaxpoolLayer*>(layers[source].get())) source = layers[source]->sources[0];
    auto* feed = dynamic_cast<ConvolutionalLayer*>(layers[source].get());
    if (!feed || !feed->batch_normalize) continue;
    for (int f = 0; f < feed->filters; f += 2) feed->scales[f] = 0, feed->biases[f] = 0;
    feed->prepare();
  }
}

size_t zeros_at_xnor_inputs(const Network& net) {
  size_t zeros = 0;
  for (const auto& layer : net.layers()) {
    auto* conv = dynamic_cast<const ConvolutionalLayer*>(layer.get());
    if (!conv || !conv->xnor || conv->sources[0] < 0) continue;
    const float* in = net.output(conv->sources[0]);
    zeros += size_t(std::count(in, in + conv->in_shapes[0].size(), 0.f));
  }
  return zeros;
}

// The README's example (OpenCV alone: its blobFromImage, its NMSBoxes) finds what our Detector
// finds on the same input floats: a frame already at the network's size (so that blobFromImage does
// not resize it), scaled as blobFromImage scales it.
void expect_example_finds(const std::string& frame, const std::string& onnx, Detector& ours,
                          const Thresholds& thresholds) {
  cv::Mat bgr = cv::imread(frame, cv::IMREAD_COLOR), rgb;
  cv::resize(bgr, bgr, cv::Size(256, 256));
  const std::string image = fs::path(onnx).parent_path().string() + "/frame256.png";
  ASSERT_TRUE(cv::imwrite(image, bgr));
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const CommandResult run = run_shell(std::string(XYOLO_ONNX_EXAMPLE) + " " + onnx + " " + image +
                                      " 256 256 " + std::to_string(thresholds.confidence));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::vector<Detection> printed;
  std::istringstream lines(run.output);
  for (Detection d; lines >> d.cls >> d.confidence >> d.box.x1 >> d.box.y1 >> d.box.x2 >> d.box.y2;)
    printed.push_back(d);
  const cv::Mat blob = cv::dnn::blobFromImage(bgr, 1 / 255.0, bgr.size(), cv::Scalar(), true);
  const std::vector<Detection> expected =
      ours.detect_input(blob.ptr<float>(), rgb.cols, rgb.rows, thresholds);
  ASSERT_EQ(printed.size(), expected.size()) << run.output;
  for (const Detection& e : expected)
    EXPECT_TRUE(std::any_of(printed.begin(), printed.end(),
                            [&](const Detection& p) {
                              return p.cls == e.cls &&
                                     std::fabs(p.confidence - e.confidence) < 1e-3f &&
                                     iou(p.box, e.box) > .98f;  // printed to 0.01 px
                            }))
        << "class " << e.cls << " " << e.confidence << " at " << e.box.x1 << "," << e.box.y1;
}

}  // namespace

TEST(OnnxExport, FloatXyoloHeadsMatchOpenCv) {
  TempDir dir{"xyolo-onnx-float"};
  Network net = random_network(xyolo_cfg_text(true), dir, 31);
  expect_heads_match(net, random_image(net.input_shape(), 9), dir.str("model.onnx"));
}

// The paper's network, layers m-p XNOR, with half the channels at each XNOR input exactly 0:
// Darknet binarises 0 to -1, ONNX's Sign alone would give 0.
TEST(OnnxExport, XnorXyoloWithExactZerosAtItsXnorInputs) {
  TempDir dir{"xyolo-onnx-xnor"};
  Network net = random_network(xyolo_cfg_text(false), dir, 32);
  zero_xnor_inputs(net);
  const std::vector<float> image = random_image(net.input_shape(), 10);
  expect_heads_match(net, image, dir.str("model.onnx"));
  EXPECT_GT(zeros_at_xnor_inputs(net), 1000u);
}

// An XNOR first layer sees the image itself: black pixels are exact zeros.
TEST(OnnxExport, XnorFirstLayerOnAnImageWithZeros) {
  TempDir dir{"xyolo-onnx-first"};
  Network net = random_network(
      "[net]\nwidth=32\nheight=24\nchannels=3\n"
      "[convolutional]\nbatch_normalize=1\nxnor=1\nfilters=8\nsize=3\nstride=1\npad=1\n"
      "activation=leaky\n"
      "[maxpool]\nsize=2\nstride=1\n"
      "[convolutional]\nsize=1\nstride=1\nfilters=7\nactivation=linear\n"
      "[yolo]\nmask=0\nanchors=4,6\nclasses=2\nnum=1\n",
      dir, 33);
  std::vector<float> image = random_image(net.input_shape(), 11);
  for (size_t i = 0; i < image.size(); i += 3) image[i] = 0;
  expect_heads_match(net, image, dir.str("model.onnx"));
}

// AlexeyAB's scale_x_y in a head: x and y = logistic * s - (s - 1) / 2, in the graph too.
TEST(OnnxExport, ScaleXYHeads) {
  TempDir dir{"xyolo-onnx-scale"};
  Network net = random_network(
      "[net]\nwidth=32\nheight=24\nchannels=3\n"
      "[convolutional]\nbatch_normalize=1\nfilters=8\nsize=3\nstride=2\npad=1\nactivation=leaky\n"
      "[convolutional]\nsize=1\nstride=1\nfilters=14\nactivation=linear\n"
      "[yolo]\nmask=0,1\nanchors=4,6, 9,9\nclasses=2\nnum=2\nscale_x_y=1.2\n",
      dir, 36);
  expect_heads_match(net, random_image(net.input_shape(), 14), dir.str("model.onnx"));
}

// AlexeyAB's [route] groups (yolov4-tiny's CSP blocks) become a Slice of the channels.
TEST(OnnxExport, RouteGroupsHeads) {
  TempDir dir{"xyolo-onnx-groups"};
  Network net = random_network(
      "[net]\nwidth=32\nheight=32\nchannels=3\n"
      "[convolutional]\nbatch_normalize=1\nfilters=8\nsize=3\nstride=2\npad=1\nactivation=leaky\n"
      "[route]\nlayers=-1\ngroups=2\ngroup_id=1\n"
      "[convolutional]\nbatch_normalize=1\nfilters=6\nsize=3\nstride=1\npad=1\nactivation=leaky\n"
      "[route]\nlayers=-1,-3\n"
      "[convolutional]\nsize=1\nstride=1\nfilters=14\nactivation=linear\n"
      "[yolo]\nmask=0,1\nanchors=4,6, 9,9\nclasses=2\nnum=2\n",
      dir, 38);
  expect_heads_match(net, random_image(net.input_shape(), 15), dir.str("model.onnx"));
}

// yolov3-tiny and yolov4-tiny as a team would otherwise pick them, and the candidate members of
// the family (three heads, nine anchors, wider layers).
TEST(OnnxExport, YoloV3TinyAndTheCandidateMembers) {
  for (const std::string name : {"yolov3-tiny.cfg", "yolov4-tiny.cfg", "yolov3-tiny-xnor.cfg",
                                 "xyolo-3head.cfg", "xyolo-2x.cfg", "xyolo-2x-3head.cfg"}) {
    SCOPED_TRACE(name);
    TempDir dir{"xyolo-onnx-tiny"};
    Network net = random_network(example_cfg(name), dir, 34);
    expect_heads_match(net, random_image(net.input_shape(), 12), dir.str("model.onnx"));
  }
}

// `detections` row by row against Darknet's decoding of our own [yolo] outputs: boxes in input
// pixels within 1e-3 px + 1e-4, confidences within 1e-6 + 1e-4.
TEST(OnnxExport, DecodedDetectionsEqualOurDecoding) {
  TempDir dir{"xyolo-onnx-decode"};
  Network net = random_network(xyolo_cfg_text(false), dir, 35);
  const std::vector<float> image = random_image(net.input_shape(), 13);
  OnnxOptions options;
  options.decode = true;
  const OnnxGraph graph = export_onnx(net, dir.str("model.onnx"), options);
  ASSERT_EQ(graph.outputs.size(), 1u);
  EXPECT_EQ(graph.outputs[0].name, "detections");
  net.forward(image.data());
  const cv::Mat theirs = opencv_forward(dir.str("model.onnx"), net, image, {"detections"})[0];
  const int w = net.options().width, h = net.options().height;
  size_t row = 0, checked = 0;
  for (size_t i : yolo_layers(net)) {
    const auto& yolo = static_cast<const YoloLayer&>(*net.layers()[i]);
    Candidates candidates;  // cell by cell, anchor by anchor
    decode_yolo(yolo, net.output(i), w, h, -1, candidates);
    const size_t cells = size_t(yolo.out_shape.w) * yolo.out_shape.h, anchors = yolo.mask.size();
    ASSERT_EQ(candidates.size(), cells * anchors);
    for (size_t a = 0; a < anchors; ++a)
      for (size_t p = 0; p < cells; ++p, ++row) {
        const size_t c = p * anchors + a;
        const Box& b = candidates.boxes[c];
        const float expected[] = {b.x1 * w, b.y1 * h, b.x2 * w, b.y2 * h};
        const float* got = theirs.ptr<float>(0, int(row));
        const Mismatch box = compare(got, expected, 4, 1e-3, 1e-4);
        const Mismatch confidence = compare(got + 4, candidates.probabilities_of(c),
                                            size_t(candidates.classes), 1e-6, 1e-4);
        ASSERT_LE(box.worst, 1.0) << "row " << row << " coordinate " << box.index;
        ASSERT_LE(confidence.worst, 1.0) << "row " << row << " class " << confidence.index;
        ++checked;
      }
  }
  EXPECT_EQ(int64_t(checked), graph.outputs[0].shape[1]);
  EXPECT_EQ(theirs.size[1], graph.outputs[0].shape[1]);
  EXPECT_EQ(theirs.size[2], 4 + 2);
}

TEST(OnnxExport, ANetworkWithoutYoloLayersIsRefused) {
  TempDir dir{"xyolo-onnx-none"};
  Network net = random_network(
      "[net]\nwidth=8\nheight=8\nchannels=3\n[convolutional]\nfilters=2\nsize=1\n", dir, 1);
  EXPECT_NE(message_of<ModelError>([&] {
              export_onnx(net, dir.str("x.onnx"), {});
            }).find("no [yolo] layer"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir.path() / "x.onnx"));
}

// Debian's python3-onnx lives with Debian's python3, which a pyenv or venv on PATH may hide.
std::string python_with_onnx() {
  for (const std::string python : {"python3", "/usr/bin/python3"})
    if (run_shell(python + " -c 'import onnx' 2>/dev/null").exit_code == 0) return python;
  return "";
}

TEST(OnnxExport, PythonOnnxCheckerAcceptsEveryExport) {
  const std::string python = python_with_onnx();
  if (python.empty())
    GTEST_SKIP() << "python3-onnx is absent (bash scripts/setup.sh installs it): the checker is "
                    "not run";
  TempDir dir{"xyolo-onnx-checker"};
  std::vector<std::string> files;
  const std::pair<std::string, std::string> cfgs[] = {
      {"float", xyolo_cfg_text(true)},
      {"xnor", xyolo_cfg_text(false)},
      {"tiny", example_cfg("yolov3-tiny.cfg")},
      {"tiny-xnor", example_cfg("yolov3-tiny-xnor.cfg")}};
  for (const auto& [name, text] : cfgs)
    for (bool decode : {false, true}) {
      Network net = random_network(text, dir, 2);
      OnnxOptions options;
      options.decode = decode;
      files.push_back(dir.str(name + (decode ? "-decoded" : "") + ".onnx"));
      export_onnx(net, files.back(), options);
    }
  // One interpreter for every file: importing onnx takes about a second.
  std::string arguments;
  for (const std::string& file : files) arguments += " " + file;
  const CommandResult checked =
      run_shell(python +
                " -c 'import onnx, sys\nfor f in sys.argv[1:]:\n  m = onnx.load(f)\n"
                "  onnx.checker.check_model(m, full_check=True)\n  print(f, \"opset\", "
                "m.opset_import[0].version)' " +
                arguments + " 2>&1");
  EXPECT_EQ(checked.exit_code, 0) << checked.output;
  for (const std::string& file : files)
    EXPECT_NE(checked.output.find(file + " opset 11"), std::string::npos) << checked.output;
}

// The command on a model `xyolo train` wrote: the export is recorded in model.json (schema-valid,
// its sha256 right), and on real frames OpenCV's `detections` after our NMS give the detections of
// our runtime.
TEST(OnnxExport, TrainedModelSameDetectionsOnRealFrames) {
  XYOLO_REQUIRE_SHARED_DATA(frames, "robocup_ml/images");
  TempDir dir{"xyolo-onnx-trained"};
  ASSERT_FALSE(synthetic_dataset(dir, 24, 5).empty());
  const CommandResult trained = run_xyolo("train " + dir.str("data") + " -o " + dir.str("run") +
                                          " --iterations 20 --eval-every 1000it --quiet");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  const CommandResult exported =
      run_xyolo("export " + dir.str("run/model") + " --format onnx --decode");
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const fs::path onnx = dir.path() / "run/model/model.onnx";
  ASSERT_TRUE(fs::exists(onnx)) << exported.output;
  const nlohmann::json manifest =
      nlohmann::json::parse(read_text(dir.path() / "run/model/model.json"));
  EXPECT_TRUE(xyolo::dataset::validate_against_schema(manifest, "model.schema.json").empty());
  ASSERT_TRUE(manifest.contains("onnx")) << manifest.dump(2);
  EXPECT_EQ(manifest["onnx"]["file"], "model.onnx");
  EXPECT_EQ(manifest["onnx"]["opset"], kOnnxOpset);
  EXPECT_EQ(manifest["onnx"]["sha256"], xyolo::dataset::sha256_file(onnx.string()));
  EXPECT_EQ(manifest["onnx"]["outputs"][0]["name"], "detections");

  Detector ours(dir.str("run/model/model.cfg"), dir.str("run/model/model.weights"));
  cv::dnn::Net theirs = cv::dnn::readNetFromONNX(onnx.string());
  const int w = ours.network().options().width, h = ours.network().options().height;
  const Thresholds thresholds{.005f, .45f, 0};  // eval's: a 20-iteration model is unsure
  std::vector<float> input(size_t(3) * w * h);
  size_t frames_seen = 0, detections = 0;
  for (const auto& entry : fs::directory_iterator(frames)) {
    if (entry.path().extension() != ".png" && entry.path().extension() != ".jpg") continue;
    if (frames_seen++ == 4) break;
    cv::Mat bgr = cv::imread(entry.path().string(), cv::IMREAD_COLOR), rgb;
    ASSERT_FALSE(bgr.empty()) << entry.path();
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    prepare_input(rgb.data, rgb.cols, rgb.rows, w, h, false, input.data());
    const std::vector<Detection> expected =
        ours.detect_input(input.data(), rgb.cols, rgb.rows, thresholds);
    const int shape[] = {1, 3, h, w};
    theirs.setInput(cv::Mat(4, shape, CV_32F, input.data()));
    const cv::Mat rows = theirs.forward("detections");
    Candidates candidates(rows.size[2] - 4);
    for (int r = 0; r < rows.size[1]; ++r) {
      const float* v = rows.ptr<float>(0, r);
      float* probabilities = candidates.add({v[0] / w, v[1] / h, v[2] / w, v[3] / h}, 0);
      for (int k = 0; k < candidates.classes; ++k)
        probabilities[k] = v[4 + k] > thresholds.confidence ? v[4 + k] : 0;
    }
    nms_per_class(candidates, thresholds.nms);
    const std::vector<Detection> got =
        to_detections(candidates, thresholds.confidence, rgb.cols, rgb.rows, w, h, false);
    ASSERT_EQ(got.size(), expected.size()) << entry.path();
    for (const Detection& e : expected) {
      const bool found = std::any_of(got.begin(), got.end(), [&](const Detection& g) {
        return g.cls == e.cls && std::fabs(g.confidence - e.confidence) < 1e-4f &&
               iou(g.box, e.box) > .999f;
      });
      EXPECT_TRUE(found) << entry.path() << ": class " << e.cls << " at " << e.box.x1 << ","
                         << e.box.y1;
    }
    detections += expected.size();
    if (frames_seen == 1)
      expect_example_finds(entry.path().string(), onnx.string(), ours, thresholds);
  }
  EXPECT_EQ(frames_seen, 5u);
  EXPECT_GT(detections, 0u);
}

TEST(OnnxExport, CommandErrorsInOneLine) {
  TempDir dir{"xyolo-onnx-command"};
  const CommandResult missing = run_xyolo("export " + dir.str("absent"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_EQ(std::count(missing.output.begin(), missing.output.end(), '\n'), 1) << missing.output;
  const CommandResult format = run_xyolo("export " + dir.str("absent") + " --format tflite");
  EXPECT_EQ(format.exit_code, 2) << format.output;
}
