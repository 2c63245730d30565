#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "infer_support.h"
#include "test_support.h"
#include "xyolo/infer/error.h"
#include "xyolo/infer/network.h"

using namespace xyolo::infer;
using namespace xyolo::testing;

namespace {

std::string error_of(const std::string& cfg) {
  return message_of<ModelError>([&] { Network::from_cfg(parse_cfg(cfg, "m.cfg")); });
}

const char* kNet = "[net]\nwidth=16\nheight=16\nchannels=3\n";

}  // namespace

TEST(Cfg, TheProjectsNetworkHasThePapersShapes) {
  const Network net = Network::from_cfg(parse_cfg(xyolo_cfg_text(false), "xyolo.cfg"));
  ASSERT_EQ(net.layers().size(), 24u);
  EXPECT_EQ(net.input_shape(), (Shape{3, 256, 256}));
  EXPECT_EQ(net.layers()[11]->out_shape, (Shape{64, 8, 8})) << "maxpool 2x2/1 keeps 8x8";
  EXPECT_EQ(net.layers()[15]->out_shape, (Shape{21, 8, 8}));
  EXPECT_EQ(net.layers()[17]->out_shape, (Shape{32, 8, 8})) << "route -4 -> layer 13";
  EXPECT_EQ(net.layers()[20]->out_shape, (Shape{48, 16, 16})) << "route -1,8";
  EXPECT_EQ(net.layers()[22]->out_shape, (Shape{21, 16, 16}));
  int xnor = 0;
  size_t parameters = 0;
  double flops = 0, binary = 0;
  for (const auto& l : net.layers()) {
    if (auto* c = dynamic_cast<const ConvolutionalLayer*>(l.get())) xnor += c->xnor;
    parameters += l->parameter_count();
    flops += l->float_ops();
    binary += l->binary_ops();
  }
  EXPECT_EQ(xnor, 4) << "layers m, n, o, p";
  EXPECT_EQ(parameters, 138848u) << "Darknet wrote 20 + 4 x 138,848 bytes for this network";
  EXPECT_NEAR((flops + binary) / 1e9, 0.039, 0.001)
      << "the paper's 0.039 BFLOPs count XNOR as FLOPs";
  const auto* yolo = dynamic_cast<const YoloLayer*>(net.layers()[16].get());
  ASSERT_NE(yolo, nullptr);
  EXPECT_EQ(yolo->mask, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(yolo->classes, 2);
  EXPECT_FLOAT_EQ(yolo->jitter, .3f);
}

TEST(Cfg, BadCfgsNameTheLine) {
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\nfilters=2\nsize=3\nfliters=4\n"),
            "m.cfg:8: [convolutional] fliters=4: unknown key for [convolutional] (keys read here: "
            "filters, size)");
  EXPECT_EQ(error_of(std::string(kNet) + "[dropout]\n"),
            "m.cfg:5: [dropout] unknown section (known: net, convolutional, maxpool, upsample, "
            "route, yolo)");
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\nfilters=two\n"),
            "m.cfg:6: [convolutional] filters=two: expected an integer");
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\nactivation=relu\n"),
            "m.cfg:5: [convolutional] activation=relu is not supported (linear, leaky, logistic)");
  EXPECT_EQ(
      error_of(std::string(kNet) +
               "[convolutional]\nfilters=20\n[yolo]\nclasses=2\nnum=3\nanchors=1,2,3,4,5,6\n"),
      "m.cfg:7: [yolo] with 3 masks and 2 classes needs filters=21 in the layer before, which has "
      "20");
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\n[route]\nlayers=-3\n"),
            "m.cfg:6: [route] layer -3 is not an earlier layer (this is layer 1)");
  EXPECT_EQ(error_of(std::string(kNet) +
                     "[convolutional]\n[maxpool]\nsize=2\nstride=2\n[route]\nlayers=-1,-2\n"),
            "m.cfg:9: [route] joins 8x8x1 and 16x16x1: widths and heights must match");
  EXPECT_EQ(error_of("[net]\nwidth=16\n"), "m.cfg:1: [net] needs width, height and channels");
  EXPECT_EQ(error_of("width=16\n"), "m.cfg:1: key=value before the first [section]");
  EXPECT_EQ(error_of("[net\n"), "m.cfg:1: section header without ']': [net");
}

// Issue 19: a cfg that would need more memory than the machine has is refused at the layer that
// crosses the limit, before anything is allocated; values that would overflow a shape are refused.
TEST(Cfg, TooLargeForTheMachineIsRefusedAtItsLayerBeforeAllocating) {
  // 16384 x 16384 x 7 floats are 7 GiB a layer: 20 of them are more than any machine this runs on.
  std::string big = "[net]\nwidth=16384\nheight=16384\nchannels=3\n";
  for (int i = 0; i < 20; ++i) big += "[convolutional]\nfilters=7\nsize=1\n";
  const std::string message = error_of(big);
  ASSERT_GT(machine_memory_bytes(), 0u) << "Linux reports its physical memory";
  EXPECT_EQ(message.rfind("m.cfg:", 0), 0u) << message;
  EXPECT_NE(message.find(": [convolutional]: the network's outputs and parameters up to this "
                         "layer need "),
            std::string::npos)
      << message;
  EXPECT_NE(message.find(" GiB this machine has"), std::string::npos) << message;
  // The same network fits a limit it is under, and is refused under a limit it is over.
  const std::string small = std::string(kNet) + "[convolutional]\nfilters=16\nsize=3\npad=1\n";
  EXPECT_NO_THROW(Network::from_cfg(parse_cfg(small, "m.cfg"), 1 << 20));
  EXPECT_EQ(message_of<ModelError>([&] { Network::from_cfg(parse_cfg(small, "m.cfg"), 1024); }),
            "m.cfg:5: [convolutional]: the network's outputs and parameters up to this layer "
            "need 18 KiB, more than the limit of 1 KiB");
}

TEST(Cfg, ValuesThatWouldOverflowAShapeAreRefused) {
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\nfilters=99999999999\n"),
            "m.cfg:6: [convolutional] filters=99999999999: expected an integer");
  EXPECT_EQ(error_of(std::string(kNet) + "[upsample]\nstride=2147483647\n"),
            "m.cfg:5: [upsample] would output 34359738352x34359738352x3: every side must be at "
            "least 1, and the whole at most 2^31 values");
  EXPECT_EQ(error_of(std::string(kNet) + "[maxpool]\nsize=40\nstride=1\npadding=0\n"),
            "m.cfg:5: [maxpool] would output -23x-23x3: every side must be at least 1, and the "
            "whole at most 2^31 values");
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\nfilters=18\n[yolo]\nmask=1e10\n"),
            "m.cfg:8: [yolo] mask=1e10: expected a comma-separated list of integers");
  EXPECT_EQ(error_of(std::string(kNet) + "[convolutional]\n[yolo]\nnum=2147483647\n"),
            "m.cfg:6: [yolo] num must be 1 to 4096");
  EXPECT_EQ(message_of<ModelError>([] {
              Network::from_cfg(Cfg{"m.cfg", {}});
            }),
            "m.cfg: no [sections]: not a Darknet cfg");
}

// Issue 19: a cfg of 10,000 layers loads, in well under the 60 s the issue allows.
TEST(Cfg, TenThousandLayersLoad) {
  std::string cfg = std::string(kNet);
  for (int i = 0; i < 5000; ++i)
    cfg += "[convolutional]\nfilters=8\nsize=1\nactivation=leaky\n[route]\nlayers=-1\n";
  const auto start = std::chrono::steady_clock::now();
  const Network net = Network::from_cfg(parse_cfg(cfg, "deep.cfg"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(net.layers().size(), 10000u);
  EXPECT_EQ(net.layers().back()->out_shape, (Shape{8, 16, 16}));
  EXPECT_LT(seconds, 10.0);
}

// Found by fuzz_weights: a header whose major version is near 2^31 overflowed int in the test
// of how wide `seen` is. Such a header is the old, narrow layout.
TEST(Weights, AHostileVersionIsTheNarrowHeader) {
  EXPECT_FALSE((WeightsHeader{855638016, 0, 0}).wide_seen());
  EXPECT_FALSE((WeightsHeader{2147483647, 2147483647, 0}).wide_seen());
  EXPECT_TRUE((WeightsHeader{0, 2, 0}).wide_seen());
  EXPECT_FALSE((WeightsHeader{0, 1, 0}).wide_seen());
}

TEST(Weights, RoundTripIsByteIdenticalAndMismatchesAreErrors) {
  TempDir dir;
  write_text(dir.path() / "m.cfg", xyolo_cfg_text(false));
  Network net = Network::from_cfg_file(dir.str("m.cfg"));
  randomize(net, 3);
  net.header().seen = 12;
  net.save_weights(dir.str("a.weights"));
  EXPECT_EQ(std::filesystem::file_size(dir.path() / "a.weights"), 20u + 4u * 138848u);
  Network again = Network::from_cfg_file(dir.str("m.cfg"));
  again.load_weights(dir.str("a.weights"));
  EXPECT_EQ(again.header().seen, 12u);
  again.save_weights(dir.str("b.weights"));
  EXPECT_TRUE(read_text(dir.path() / "a.weights") == read_text(dir.path() / "b.weights"));

  const std::string bytes = read_text(dir.path() / "a.weights");
  write_text(dir.path() / "short.weights", bytes.substr(0, bytes.size() - 4));
  const std::string short_error =
      message_of<ModelError>([&] { again.load_weights(dir.str("short.weights")); });
  EXPECT_NE(short_error.find(dir.str("m.cfg") + ":"), std::string::npos) << short_error;
  EXPECT_NE(short_error.find("holds 138847 floats after its header, the cfg needs 138848 (1 too "
                             "few; it runs out in the [convolutional] at line "),
            std::string::npos)
      << short_error;
  write_text(dir.path() / "long.weights", bytes + std::string(8, '\0'));
  EXPECT_EQ(message_of<ModelError>([&] { again.load_weights(dir.str("long.weights")); }),
            dir.str("m.cfg") + ": weights file " + dir.str("long.weights") +
                " holds 138850 floats after its header, the cfg needs 138848 (2 too many): a "
                "cfg/weights mismatch");
  write_text(dir.path() / "odd.weights", bytes + std::string(3, '\0'));
  EXPECT_NE(message_of<ModelError>([&] {
              again.load_weights(dir.str("odd.weights"));
            }).find("138848 floats and 3 stray bytes"),
            std::string::npos);
  // From a pipe, whose size is unknown beforehand, the reader finds the same mismatches as it
  // reads.
  std::signal(SIGPIPE,
              SIG_IGN);  // a reader that stops early makes the writer's write fail, not kill
  const auto load_through_pipe = [&](const std::string& content) {
    int ends[2];
    EXPECT_EQ(pipe(ends), 0);
    std::thread writer([&] {
      for (size_t at = 0; at < content.size();) {
        const ssize_t n = write(ends[1], content.data() + at, content.size() - at);
        if (n <= 0) break;
        at += size_t(n);
      }
      close(ends[1]);
    });
    const std::string error =
        message_of<ModelError>([&] { again.load_weights("/dev/fd/" + std::to_string(ends[0])); });
    close(ends[0]);  // a reader that stopped early: the writer's next write fails and it ends
    writer.join();
    return error;
  };
  EXPECT_EQ(load_through_pipe(bytes), "no error");
  EXPECT_NE(load_through_pipe(bytes.substr(0, bytes.size() - 4)).find("ends after"),
            std::string::npos);
  EXPECT_NE(load_through_pipe(bytes + std::string(8, '\0')).find("has 2 floats more"),
            std::string::npos);
  // An old header (minor 1) stores `seen` in 4 bytes.
  std::string old = bytes;
  old[4] = 1;
  old.erase(16, 4);
  write_text(dir.path() / "old.weights", old);
  again.load_weights(dir.str("old.weights"));
  EXPECT_EQ(again.header().minor, 1);
  EXPECT_EQ(again.header().seen, 12u);
}

TEST(Cfg, RouteGroupsAreCheckedAtTheirLine) {
  const auto error = [](const std::string& route) {
    return message_of<ModelError>([&] {
      Network::from_cfg(
          parse_cfg("[net]\nwidth=32\nheight=32\nchannels=3\n\n[convolutional]\n"
                    "filters=6\nsize=1\nstride=1\npad=0\nactivation=linear\n\n" +
                        route,
                    "g.cfg"));
    });
  };
  EXPECT_NE(error("[route]\nlayers=-1\ngroups=2\ngroup_id=2\n").find("g.cfg:"), std::string::npos);
  EXPECT_NE(error("[route]\nlayers=-1\ngroups=2\ngroup_id=2\n")
                .find("group_id=2 must lie in 0 .. 1 (groups=2)"),
            std::string::npos);
  EXPECT_NE(error("[route]\nlayers=-1\ngroups=4\n").find("groups=4 does not divide the 6 channels"),
            std::string::npos);
  EXPECT_EQ(error("[route]\nlayers=-1\ngroups=3\ngroup_id=2\n"), "no error");
}

// Multi-scale training's resize: the network planned at another size computes what the same cfg
// written at that size computes, with the same weights; a size its [route] cannot join is refused
// at that layer's line.
TEST(Cfg, AResizedNetworkIsTheCfgAtThatSize) {
  const std::string cfg = xyolo_cfg_text(true);
  Network net = Network::from_cfg(parse_cfg(cfg, "xyolo.cfg"));
  randomize(net, 5);
  std::string at_320x192 = cfg;
  at_320x192.replace(at_320x192.find("width=256"), 9, "width=320");
  at_320x192.replace(at_320x192.find("height=256"), 10, "height=192");
  Network reference = Network::from_cfg(parse_cfg(at_320x192, "xyolo-320x192.cfg"));
  for (size_t i = 0; i < net.layers().size(); ++i)
    if (auto* conv = dynamic_cast<ConvolutionalLayer*>(net.layers()[i].get())) {
      auto* other = dynamic_cast<ConvolutionalLayer*>(reference.layers()[i].get());
      other->weights = conv->weights, other->biases = conv->biases, other->scales = conv->scales;
      other->rolling_mean = conv->rolling_mean, other->rolling_variance = conv->rolling_variance;
      other->prepare();
    }
  net.resize(320, 192);
  EXPECT_EQ(net.input_shape().w, 320);
  EXPECT_EQ(net.input_shape().h, 192);
  const std::vector<float> image = random_image(net.input_shape(), 9);
  net.forward(image.data());
  reference.forward(image.data());
  for (size_t i = 0; i < net.layers().size(); ++i) {
    ASSERT_EQ(net.layers()[i]->out_shape.size(), reference.layers()[i]->out_shape.size()) << i;
    const size_t n = net.layers()[i]->out_shape.size();
    EXPECT_EQ(std::vector<float>(net.output(i), net.output(i) + n),
              std::vector<float>(reference.output(i), reference.output(i) + n))
        << "layer " << i;
  }
  // 100 px: the max-pools round 25 up to 13, so the upsampled grid and the one the [route] joins
  // it to differ by one.
  try {
    net.resize(100, 100);
    FAIL() << "a size the route cannot join was accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("[route]"), std::string::npos) << e.what();
  }
  // Refused, it is still the network at its last size.
  EXPECT_EQ(net.input_shape().w, 320);
  net.forward(image.data());
  const size_t last = net.layers().size() - 1, n = net.layers()[last]->out_shape.size();
  EXPECT_EQ(std::vector<float>(net.output(last), net.output(last) + n),
            std::vector<float>(reference.output(last), reference.output(last) + n));
}

// A resize plans again against the memory limit the network was built under, before allocating.
TEST(Cfg, AResizeBeyondTheMemoryLimitIsRefusedAndKeepsTheSize) {
  const std::string small = std::string(kNet) + "[convolutional]\nfilters=16\nsize=3\npad=1\n";
  Network net = Network::from_cfg(parse_cfg(small, "m.cfg"), 1 << 20);  // 18 KiB at its size
  EXPECT_EQ(message_of<ModelError>([&] { net.resize(512, 512); }),
            "m.cfg:5: [convolutional]: the network's outputs and parameters up to this layer "
            "need 16.0 MiB, more than the limit of 1.0 MiB");
  EXPECT_EQ(net.input_shape().w, 16);
  EXPECT_EQ(net.layers()[0]->out_shape.size(), 16u * 16 * 16);
  net.resize(32, 32);  // 66 KiB: under the limit
  EXPECT_EQ(net.layers()[0]->out_shape.size(), 16u * 32 * 32);
}
