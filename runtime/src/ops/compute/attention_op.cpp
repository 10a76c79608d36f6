// Attention (SyNeT-specific; the importer fuses it, see pass_fuse_attention):
//   Y = softmax(scale · Q · Kᵀ, axis = -1) · V
// Q [..., S_q, D], K [..., S_k, D] (or [..., D, S_k] with k_transposed = 1),
// V [..., S_k, D_v] -> Y [..., S_q, D_v]. The leading dims (batch, heads) are
// equal on all three: no broadcasting. Attribute `scale` is required, so a
// node that means another attention (ONNX's own defaults scale to 1/sqrt(D))
// cannot run with a silently different one.
//
// With token_major = 1 the operands keep the layout of the Linear that made
// them, before the head split: Q [..., S_q, H, D], K [..., S_k, H, D],
// V [..., S_k, H, D_v] -> Y [..., S_q, H, D_v] (rank >= 3, H equal on all,
// K not transposed). The importer sets it when it drops the head-split
// Transposes around the node (pass_attention_token_major.cpp).
//
// INT8 scores (written by `synet calibrate`): with q_scale, q_zero_point and
// k_scale (all three or none), Q·Kᵀ runs on Q quantized to uint8 and K to
// symmetric int8 (ref/attention_ref.h, attention_q8_ref); the softmax and
// P·V stay FP32. Inputs and output stay float either way.
#include <cmath>
#include <utility>

#include "common/attention.h"
#include "common/attention_q8.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/attention_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

struct AttentionPlanned {
  AttentionParams p;
  Shape out;
  bool int8_scores = false;
  AttentionQ8Quant quant;
};

// The INT8 score attributes: all three or none, scales finite and > 0.
Status plan_int8_scores(const NodeView& v, AttentionPlanned* plan) {
  const int present = (v.node.find_attr("q_scale") != nullptr) + (v.node.find_attr("q_zero_point") != nullptr) +
                      (v.node.find_attr("k_scale") != nullptr);
  if (present == 0) return {};
  if (present != 3)
    return InvalidModel(cat(v.where(), "INT8 scores need all of q_scale, q_zero_point and k_scale, got ", present,
                            " of them"));
  AttentionQ8Quant& qq = plan->quant;
  qq.q_scale = v.node.attr_float("q_scale", 0.f);
  qq.k_scale = v.node.attr_float("k_scale", 0.f);
  const int64_t zp = v.node.attr_int("q_zero_point", -1);
  if (!(std::isfinite(qq.q_scale) && qq.q_scale > 0.f) || !(std::isfinite(qq.k_scale) && qq.k_scale > 0.f))
    return InvalidModel(cat(v.where(), "q_scale = ", qq.q_scale, " and k_scale = ", qq.k_scale,
                            " must be finite and > 0"));
  if (zp < 0 || zp > 255) return InvalidModel(cat(v.where(), "q_zero_point = ", zp, " must be in [0, 255] (uint8)"));
  qq.q_zero_point = static_cast<int32_t>(zp);
  plan->int8_scores = true;
  return {};
}

Expected<AttentionPlanned> plan_attention(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 3, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"scale", AttrType::kFloat},
                                        {"k_transposed", AttrType::kInt},
                                        {"token_major", AttrType::kInt},
                                        {"q_scale", AttrType::kFloat},
                                        {"q_zero_point", AttrType::kInt},
                                        {"k_scale", AttrType::kFloat}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "Q"));
  SYNET_RETURN_IF_ERROR(require_float(v, 1, "K"));
  SYNET_RETURN_IF_ERROR(require_float(v, 2, "V"));
  if (v.node.find_attr("scale") == nullptr)
    return InvalidModel(cat(v.where(), "required attribute 'scale' is missing"));
  const float scale = v.node.attr_float("scale", 1.f);
  if (!std::isfinite(scale)) return InvalidModel(cat(v.where(), "attribute 'scale' = ", scale, " must be finite"));
  const int64_t kt = v.node.attr_int("k_transposed", 0);
  if (kt != 0 && kt != 1) return InvalidModel(cat(v.where(), "attribute 'k_transposed' = ", kt, " must be 0 or 1"));

  const int64_t tm = v.node.attr_int("token_major", 0);
  if (tm != 0 && tm != 1) return InvalidModel(cat(v.where(), "attribute 'token_major' = ", tm, " must be 0 or 1"));
  if (tm == 1 && kt == 1)
    return InvalidModel(cat(v.where(), "token_major = 1 takes K as [..., S_k, H, D]; k_transposed must be 0"));

  const Shape& q_in = v.input(0)->shape;
  const Shape& k_in = v.input(1)->shape;
  const Shape& v_in = v.input(2)->shape;
  if (q_in.rank < 2 + tm)
    return InvalidModel(cat(v.where(), "Q must have rank >= ", 2 + tm,
                            tm == 1 ? " ([..., S_q, H, D])" : " ([..., S_q, D])", ", got ", q_in.to_string()));
  if (k_in.rank != q_in.rank || v_in.rank != q_in.rank)
    return InvalidModel(cat(v.where(), "Q, K and V must have the same rank, got Q ", q_in.to_string(), ", K ",
                            k_in.to_string(), ", V ", v_in.to_string()));
  AttentionPlanned plan;
  // Token-major operands are checked as the head-major ones they stand for:
  // [..., S, H, W] as [..., H, S, W].
  Shape qs = q_in, ks = k_in, vs = v_in;
  if (tm == 1) {
    const int h = q_in.rank - 2;
    if (k_in[h] != q_in[h] || v_in[h] != q_in[h])
      return InvalidModel(cat(v.where(), "token-major Q, K and V must have the same head count H (axis ", h,
                              "), got Q ", q_in.to_string(), ", K ", k_in.to_string(), ", V ", v_in.to_string()));
    for (Shape* sh : {&qs, &ks, &vs}) std::swap(sh->dims[static_cast<size_t>(h)], sh->dims[static_cast<size_t>(h - 1)]);
    plan.p.heads = std::max<int64_t>(q_in[h], 1);
  }
  const int r = qs.rank;
  plan.p.batch = 1;
  for (int i = 0; i < r - 2; ++i) {
    if (ks[i] != qs[i] || vs[i] != qs[i])
      return InvalidModel(cat(v.where(), "leading dims must be equal (no broadcasting): Q ", qs.to_string(), ", K ",
                              ks.to_string(), ", V ", vs.to_string(), " differ at axis ", i));
    plan.p.batch *= qs[i];
  }
  plan.p.s_q = qs[r - 2];
  plan.p.d = qs[r - 1];
  plan.p.k_transposed = kt == 1;
  plan.p.s_k = plan.p.k_transposed ? ks[r - 1] : ks[r - 2];
  const int64_t kd = plan.p.k_transposed ? ks[r - 2] : ks[r - 1];
  const char* k_layout = plan.p.k_transposed ? "[..., D, S_k] (k_transposed = 1)" : "[..., S_k, D]";
  if (kd != plan.p.d)
    return InvalidModel(cat(v.where(), "K ", ks.to_string(), " laid out as ", k_layout, " has D = ", kd, ", but Q ",
                            qs.to_string(), " has D = ", plan.p.d));
  if (vs[r - 2] != plan.p.s_k)
    return InvalidModel(cat(v.where(), "V ", vs.to_string(), " has ", vs[r - 2], " rows, but K ", ks.to_string(),
                            " laid out as ", k_layout, " has S_k = ", plan.p.s_k, " keys"));
  if (plan.p.s_k < 1)
    return InvalidModel(cat(v.where(), "there must be at least one key (S_k = 0 in K ", ks.to_string(), ")"));
  plan.p.d_v = vs[r - 1];
  plan.p.scale = scale;
  plan.out = q_in;
  plan.out[r - 1] = plan.p.d_v;
  SYNET_RETURN_IF_ERROR(check_shape(v, plan.out, "output Y"));
  SYNET_RETURN_IF_ERROR(plan_int8_scores(v, &plan));
  return plan;
}

class AttentionRefKernel final : public Kernel {
 public:
  AttentionRefKernel(const AttentionParams& p, int threads) : p_(p), threads_(threads < 1 ? 1 : threads) {}
  size_t scratch_bytes() const override { return attention_ref_scratch_floats(p_, threads_) * sizeof(float); }
  const char* name() const override { return "attention_f32_ref"; }
  Status run(const KernelArgs& a) override {
    attention_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), a.inputs[2].as<const float>(),
                      a.outputs[0].as<float>(), static_cast<float*>(a.scratch), threads_, a.pool);
    return {};
  }

 private:
  AttentionParams p_;
  int threads_;
};

class AttentionFlashKernel final : public Kernel {
 public:
  explicit AttentionFlashKernel(const AttentionPlan& plan) : plan_(plan) {}
  size_t scratch_bytes() const override { return plan_.scratch_bytes(); }
  const char* name() const override { return plan_.uk.name; }
  Status run(const KernelArgs& a) override {
    attention_run(plan_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), a.inputs[2].as<const float>(),
                  a.outputs[0].as<float>(), a.scratch, a.pool);
    return {};
  }

 private:
  AttentionPlan plan_;
};

class AttentionQ8RefKernel final : public Kernel {
 public:
  AttentionQ8RefKernel(const AttentionParams& p, const AttentionQ8Quant& qq, int threads)
      : p_(p), qq_(qq), threads_(threads < 1 ? 1 : threads) {}
  size_t scratch_bytes() const override { return attention_q8_ref_scratch_bytes(p_, threads_); }
  const char* name() const override { return "attention_q8_ref"; }
  Status run(const KernelArgs& a) override {
    attention_q8_ref(p_, qq_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(),
                     a.inputs[2].as<const float>(), a.outputs[0].as<float>(), a.scratch, threads_, a.pool);
    return {};
  }

 private:
  AttentionParams p_;
  AttentionQ8Quant qq_;
  int threads_;
};

class AttentionQ8Kernel final : public Kernel {
 public:
  explicit AttentionQ8Kernel(AttentionQ8Plan plan) : plan_(std::move(plan)) {}
  size_t scratch_bytes() const override { return plan_.scratch_bytes(); }
  const char* name() const override { return plan_.name.c_str(); }
  Status run(const KernelArgs& a) override {
    attention_q8_run(plan_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(),
                     a.inputs[2].as<const float>(), a.outputs[0].as<float>(), a.scratch, a.pool);
    return {};
  }

 private:
  AttentionQ8Plan plan_;
};

}  // namespace

Status attention_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(AttentionPlanned plan, plan_attention(v));
  set_output(v, 0, DType::kFloat32, plan.out);
  return {};
}

Expected<std::unique_ptr<Kernel>> attention_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(AttentionPlanned plan, plan_attention(v));
  if (plan.int8_scores) {
    if (config.isa == IsaLevel::kScalar)
      return make_kernel<AttentionQ8RefKernel>(plan.p, plan.quant, config.num_threads);
    return make_kernel<AttentionQ8Kernel>(
        attention_q8_plan(config.isa, config.cpu, plan.p, plan.quant, config.num_threads));
  }
  if (config.isa == IsaLevel::kScalar) return make_kernel<AttentionRefKernel>(plan.p, config.num_threads);
  return make_kernel<AttentionFlashKernel>(attention_plan(attention_ukernel(config.isa), plan.p, config.num_threads));
}

// The two matrix products; the softmax's exps are not multiply-accumulates.
uint64_t attention_macs(const NodeView& v) {
  auto plan = plan_attention(v);
  if (!plan.ok()) return 0;
  const AttentionParams& p = plan->p;
  return mul_macs({p.batch, p.s_q, p.s_k, p.d + p.d_v});
}

}  // namespace synet::compute
