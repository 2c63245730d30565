#include "onednn_conv.h"

#include <dnnl.hpp>

namespace xyolo::train {

namespace {

using dims = dnnl::memory::dims;
using tag = dnnl::memory::format_tag;
constexpr auto f32 = dnnl::memory::data_type::f32;

dnnl::engine& cpu() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

// A tensor in the primitive's chosen format, fed from (or drained into) a plain user buffer: the
// reorders are built once; when the formats agree the user buffer is used in place.
struct Staged {
  dnnl::memory::desc plain_desc;
  dnnl::memory inner;
  dnnl::reorder to_inner, to_plain;
  bool same = false;

  Staged(const dnnl::memory::desc& plain, const dnnl::memory::desc& chosen, bool accumulate_out)
      : plain_desc(plain), inner(chosen, cpu()), same(plain == chosen && !accumulate_out) {
    dnnl::memory user(plain, cpu(), DNNL_MEMORY_NONE);
    to_inner = dnnl::reorder(user, inner);
    dnnl::primitive_attr attr;
    if (accumulate_out) {
      dnnl::post_ops sum;
      sum.append_sum(1.f);
      attr.set_post_ops(sum);
    }
    to_plain = dnnl::reorder(inner, user, attr);
  }
  // The primitive's view of `data` (copied in unless the formats agree).
  dnnl::memory in(dnnl::stream& s, const float* data) {
    dnnl::memory user(plain_desc, cpu(), const_cast<float*>(data));
    if (same) return user;
    to_inner.execute(s, user, inner);
    return inner;
  }
  // Where the primitive writes a result destined for `data` (in place when the formats agree).
  dnnl::memory out(float* data) { return same ? dnnl::memory(plain_desc, cpu(), data) : inner; }
  // Moves the result into `data` (added to it when built with accumulate_out).
  void drain(dnnl::stream& s, float* data) {
    if (same) return;
    dnnl::memory user(plain_desc, cpu(), data);
    to_plain.execute(s, inner, user);
  }
};

}  // namespace

struct OnednnConvolution::Primitives {
  dnnl::stream stream{cpu()};
  dnnl::convolution_forward forward;
  dnnl::convolution_backward_data backward_data;
  dnnl::convolution_backward_weights backward_weights;
  std::unique_ptr<Staged> src, weights, dst;                     // forward
  std::unique_ptr<Staged> bd_diff_dst, bd_weights, bd_diff_src;  // backward data
  std::unique_ptr<Staged> bw_src, bw_diff_dst, bw_diff_weights;  // backward weights
};

OnednnConvolution::OnednnConvolution(const ConvShape& s) : p_(std::make_unique<Primitives>()) {
  const dims src_dims = {s.batch, s.in.c, s.in.h, s.in.w};
  const dims dst_dims = {s.batch, s.out.c, s.out.h, s.out.w};
  const dims w_dims = {s.out.c, s.in.c, s.size, s.size};
  const dims strides = {s.stride, s.stride};
  // Darknet's output size is (in + 2p - k) / stride + 1; oneDNN wants the right padding that gives
  // exactly that size.
  const dims pad_l = {s.padding, s.padding};
  const dims pad_r = {(s.out.h - 1) * s.stride + s.size - s.in.h - s.padding,
                      (s.out.w - 1) * s.stride + s.size - s.in.w - s.padding};
  const dnnl::memory::desc src_any(src_dims, f32, tag::any), dst_any(dst_dims, f32, tag::any),
      w_any(w_dims, f32, tag::any);
  const dnnl::memory::desc src_plain(src_dims, f32, tag::nchw), dst_plain(dst_dims, f32, tag::nchw),
      w_plain(w_dims, f32, tag::oihw);
  const auto algorithm = dnnl::algorithm::convolution_direct;

  const dnnl::convolution_forward::primitive_desc fwd(
      {dnnl::prop_kind::forward_training, algorithm, src_any, w_any, dst_any, strides, pad_l,
       pad_r},
      cpu());
  const dnnl::convolution_backward_data::primitive_desc bwd_data(
      {algorithm, src_any, w_any, dst_any, strides, pad_l, pad_r}, cpu(), fwd);
  const dnnl::convolution_backward_weights::primitive_desc bwd_weights(
      {algorithm, src_any, w_any, dst_any, strides, pad_l, pad_r}, cpu(), fwd);
  p_->forward = dnnl::convolution_forward(fwd);
  p_->backward_data = dnnl::convolution_backward_data(bwd_data);
  p_->backward_weights = dnnl::convolution_backward_weights(bwd_weights);

  p_->src = std::make_unique<Staged>(src_plain, fwd.src_desc(), false);
  p_->weights = std::make_unique<Staged>(w_plain, fwd.weights_desc(), false);
  p_->dst = std::make_unique<Staged>(dst_plain, fwd.dst_desc(), false);
  p_->bd_diff_dst = std::make_unique<Staged>(dst_plain, bwd_data.diff_dst_desc(), false);
  p_->bd_weights = std::make_unique<Staged>(w_plain, bwd_data.weights_desc(), false);
  p_->bd_diff_src = std::make_unique<Staged>(src_plain, bwd_data.diff_src_desc(), true);
  p_->bw_src = std::make_unique<Staged>(src_plain, bwd_weights.src_desc(), false);
  p_->bw_diff_dst = std::make_unique<Staged>(dst_plain, bwd_weights.diff_dst_desc(), false);
  p_->bw_diff_weights = std::make_unique<Staged>(w_plain, bwd_weights.diff_weights_desc(), true);
}

OnednnConvolution::~OnednnConvolution() = default;

void OnednnConvolution::forward(float* out, const float* in, const float* weights) {
  Primitives& p = *p_;
  p.forward.execute(p.stream, {{DNNL_ARG_SRC, p.src->in(p.stream, in)},
                               {DNNL_ARG_WEIGHTS, p.weights->in(p.stream, weights)},
                               {DNNL_ARG_DST, p.dst->out(out)}});
  p.dst->drain(p.stream, out);
  p.stream.wait();
}

void OnednnConvolution::backward(float* d_in, float* d_weights, const float* d_out, const float* in,
                                 const float* weights) {
  Primitives& p = *p_;
  p.backward_weights.execute(p.stream,
                             {{DNNL_ARG_SRC, p.bw_src->in(p.stream, in)},
                              {DNNL_ARG_DIFF_DST, p.bw_diff_dst->in(p.stream, d_out)},
                              {DNNL_ARG_DIFF_WEIGHTS, p.bw_diff_weights->out(d_weights)}});
  p.bw_diff_weights->drain(p.stream, d_weights);
  if (d_in) {
    p.backward_data.execute(p.stream, {{DNNL_ARG_DIFF_DST, p.bd_diff_dst->in(p.stream, d_out)},
                                       {DNNL_ARG_WEIGHTS, p.bd_weights->in(p.stream, weights)},
                                       {DNNL_ARG_DIFF_SRC, p.bd_diff_src->out(d_in)}});
    p.bd_diff_src->drain(p.stream, d_in);
  }
  p.stream.wait();
}

}  // namespace xyolo::train
