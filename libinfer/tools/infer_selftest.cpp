// The runtime's self-test with nothing but libinfer, for the robot's CPU or an emulator of it:
// the fast kernels against the portable reference, on random shapes and on the whole xYOLO
// network (float and XNOR variants), and the vectorised logistic against std::exp's. Prints the
// kernel that ran; exits 1 on any mismatch.
//
// Usage: infer_selftest XYOLO_CFG [--expect-kernel NAME]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "xyolo/infer/kernels.h"
#include "xyolo/infer/network.h"

using namespace xyolo::infer;

namespace {

int failures = 0;

void check(const char* what, const std::vector<float>& fast, const std::vector<float>& reference) {
  double worst = 0;
  size_t at = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    const double d =
        std::fabs(double(fast[i]) - reference[i]) / (1e-5 + 1e-4 * std::fabs(reference[i]));
    if (!(d <= worst)) worst = std::isnan(d) ? 1e30 : d, at = i;
  }
  if (worst > 1) {
    ++failures;
    std::printf("FAIL %s: at %zu %g vs %g\n", what, at, fast[at], reference[at]);
  }
}

void random_shapes(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  for (int trial = 0; trial < 40; ++trial) {
    const int size = trial % 2 ? 3 : 1, padding = size == 3 ? int(rng() % 2) : 0;
    const Shape in{1 + int(rng() % 70), size + int(rng() % 30), size + int(rng() % 30)};
    // Half the trials with 16 to 70 filters, through the filter-vectorised path.
    const bool blocks = trial % 4 >= 2;
    const int filters = blocks ? 16 + int(rng() % 55) : 1 + int(rng() % 9);
    const Shape out{filters, in.h + 2 * padding - size + 1, in.w + 2 * padding - size + 1};
    std::vector<float> x(in.size()), w(size_t(filters) * in.c * size * size), scale(filters, 1),
        shift(filters, 0);
    for (float& v : x) v = u(rng);
    for (float& v : w) v = u(rng);
    std::vector<float> reference(out.size()), fast(out.size()), scratch, packed;
    kernels::conv2d(x.data(), in, w.data(), filters, size, 1, padding, reference.data(), out,
                    scratch);
    if (blocks) kernels::pack_filter_major(w.data(), filters, in.c, size, packed);
    kernels::conv2d_stride1_fused(x.data(), in, w.data(), filters, size, padding, scale.data(),
                                  shift.data(), Activation::kLinear, fast.data(), out, scratch,
                                  blocks ? packed.data() : nullptr);
    char what[96];
    std::snprintf(what, sizeof what, "conv c=%d h=%d w=%d filters=%d size=%d pad=%d", in.c, in.h,
                  in.w, filters, size, padding);
    check(what, fast, reference);
  }
}

// The [yolo] layer's vectorised logistic against std::exp's, on this CPU's vector unit (its
// polynomial is compiled per target, and may be fused into multiply-adds).
void logistic() {
  std::vector<float> x;
  for (float v = -100; v <= 100; v += .37f) x.push_back(v);
  std::vector<float> fast = x, reference(x.size());
  kernels::logistic_in_place(fast.data(), fast.size());
  for (size_t i = 0; i < x.size(); ++i) reference[i] = 1 / (1 + std::exp(-x[i]));
  check("logistic", fast, reference);
}

void whole_network(const std::string& cfg_text, const char* name, std::mt19937& rng) {
  Network net = Network::from_cfg(parse_cfg(cfg_text, name));
  std::normal_distribution<float> normal(0, 1);
  std::uniform_real_distribution<float> u(0, 1);
  for (auto& layer : net.layers())
    if (auto* c = dynamic_cast<ConvolutionalLayer*>(layer.get())) {
      const float s = std::sqrt(2.f / float(c->weights.size() / size_t(c->filters)));
      for (float& w : c->weights) w = s * normal(rng);
      for (float& v : c->rolling_variance) v = .5f + 1.5f * u(rng);
      c->prepare();
    }
  std::vector<float> input(net.input_shape().size());
  for (float& v : input) v = u(rng);
  net.forward(input.data());
  const size_t last = net.layers().size() - 1;
  std::vector<float> fast(net.output(last),
                          net.output(last) + net.layers()[last]->out_shape.size());
  kernels::use_reference_kernels(true);
  net.forward(input.data());
  kernels::use_reference_kernels(false);
  check(name, fast, std::vector<float>(net.output(last), net.output(last) + fast.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2)
    return std::fprintf(stderr, "usage: %s XYOLO_CFG [--expect-kernel NAME]\n", argv[0]), 2;
  std::ifstream in(argv[1]);
  std::stringstream text;
  text << in.rdbuf();
  std::string cfg = text.str(), float_cfg;
  if (cfg.empty()) return std::fprintf(stderr, "%s: cannot read\n", argv[1]), 2;
  std::istringstream lines(cfg);
  for (std::string line; std::getline(lines, line);)
    if (line != "xnor=1") float_cfg += line + "\n";
  const std::string kernel = kernels::active_kernel();
  std::printf("kernel: %s\n", kernel.c_str());
  if (argc == 4 && std::strcmp(argv[2], "--expect-kernel") == 0 && kernel != argv[3]) {
    std::printf("FAIL the %s kernel did not run\n", argv[3]);
    return 1;
  }
  std::mt19937 rng(5);
  random_shapes(rng);
  logistic();
  whole_network(cfg, "xyolo xnor", rng);
  whole_network(float_cfg, "xyolo float", rng);
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "passed", failures);
  return failures ? 1 : 0;
}
