// oneDNN's convolution primitives (forward inference, formats `any`, created once) for the 13
// convolutions of xYOLO's float variant against ours, per layer, in the same run. oneDNN is a
// benchmark-only peer. Single thread: run with OMP_NUM_THREADS=1 (bench/run_runtime_bench.sh does).
// Usage: bench_onednn XYOLO_CFG [runs]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

#include <dnnl.hpp>

#include "timing.h"
#include "xyolo/infer/kernels.h"
#include "xyolo/infer/network.h"

using namespace xyolo::infer;

namespace {

double median_ms(const std::function<void()>& run, int runs) {
  return xyolo::bench::median_ms(run, runs, 10);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return std::fprintf(stderr, "usage: %s XYOLO_CFG [runs]\n", argv[0]), 2;
  const int runs = argc > 2 ? std::atoi(argv[2]) : 300;
  std::ifstream in(argv[1]);
  std::stringstream text;
  text << in.rdbuf();
  std::string cfg;
  for (std::string line; std::getline(text, line);)
    if (line != "xnor=1") cfg += line + "\n";
  Network net = Network::from_cfg(parse_cfg(cfg, argv[1]));
  std::vector<float> input(net.input_shape().size(), .5f);
  net.forward(input.data());

  dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  dnnl::stream stream(engine);
  using tag = dnnl::memory::format_tag;
  using dt = dnnl::memory::data_type;
  std::printf("kernel (ours): %s; medians of %d runs, ms\n%5s  %-26s %10s %10s %8s %s\n",
              kernels::active_kernel(), runs, "layer", "convolution", "oneDNN", "ours", "ratio",
              "oneDNN implementation");
  double total_dnnl = 0, total_ours = 0;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const auto* conv = dynamic_cast<const ConvolutionalLayer*>(net.layers()[i].get());
    if (!conv) continue;
    const Shape s = conv->in_shapes[0], o = conv->out_shape;
    const dnnl::memory::dims src_dims = {1, s.c, s.h, s.w}, dst_dims = {1, o.c, o.h, o.w};
    const dnnl::memory::dims w_dims = {conv->filters, s.c, conv->size, conv->size};
    const dnnl::memory::desc src_any(src_dims, dt::f32, tag::any),
        dst_any(dst_dims, dt::f32, tag::any);
    const dnnl::memory::desc w_any(w_dims, dt::f32, tag::any),
        bias_md({conv->filters}, dt::f32, tag::a);
    const dnnl::convolution_forward::desc desc(
        dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct, src_any, w_any,
        bias_md, dst_any, {conv->stride, conv->stride}, {conv->padding, conv->padding},
        {conv->padding, conv->padding});
    const dnnl::convolution_forward::primitive_desc pd(desc, engine);
    // Inputs and weights are reordered into oneDNN's chosen formats once, outside the timing.
    dnnl::memory src_plain(
        {src_dims, dt::f32, tag::nchw}, engine,
        const_cast<float*>(conv->sources[0] < 0 ? input.data()
                                                : net.output(size_t(conv->sources[0]))));
    dnnl::memory w_plain({w_dims, dt::f32, tag::oihw}, engine,
                         const_cast<float*>(conv->weights.data()));
    dnnl::memory src(pd.src_desc(), engine), weights(pd.weights_desc(), engine),
        dst(pd.dst_desc(), engine);
    dnnl::memory bias(bias_md, engine, const_cast<float*>(conv->biases.data()));
    dnnl::reorder(src_plain, src).execute(stream, src_plain, src);
    dnnl::reorder(w_plain, weights).execute(stream, w_plain, weights);
    stream.wait();
    const dnnl::convolution_forward primitive(pd);
    const double dnnl_ms = median_ms(
        [&] {
          primitive.execute(stream, {{DNNL_ARG_SRC, src},
                                     {DNNL_ARG_WEIGHTS, weights},
                                     {DNNL_ARG_BIAS, bias},
                                     {DNNL_ARG_DST, dst}});
          stream.wait();
        },
        runs);
    std::vector<const float*> sources = {
        conv->sources[0] < 0 ? input.data() : net.output(size_t(conv->sources[0]))};
    std::vector<float> out(o.size());
    const double ours_ms = median_ms([&] { conv->forward(sources, out.data()); }, runs);
    total_dnnl += dnnl_ms, total_ours += ours_ms;
    std::printf("%5zu  %-26s %10.4f %10.4f %8.2f %s\n", i, conv->summary().c_str(), dnnl_ms,
                ours_ms, dnnl_ms / ours_ms, pd.impl_info_str());
  }
  std::printf("%5s  %-26s %10.4f %10.4f %8.2f\n", "all", "13 convolutions", total_dnnl, total_ours,
              total_dnnl / total_ours);
  std::printf(
      "(ours includes batch-norm and the activation, fused; oneDNN is the convolution with bias "
      "alone)\n");
  return 0;
}
