// MatMul (numpy semantics: 1-D operands, broadcast batch dims) and Gemm.
// MatMul takes an optional third input, a constant bias of N floats added to
// every output row (the importer's fuse_matmul_bias folds MatMul + Add into
// it); it is added after the product, as the separate Add did.
// With attribute `split` (ints, one width per output, summing to N; B a
// constant matrix) MatMul writes column windows of its product to separate
// outputs: the importer's split_linear_outputs folds the Slices that cut a
// ViT's QKV projection into Q, K and V this way, so the GEMM stores each
// tile once, where it belongs.
// Both MatMul and Gemm take input 3, a residual with as many elements as
// the output, added in the output's row-major order after the bias (the
// importer's fuse_linear_residual: a ViT block's skip connection, reached
// through Reshapes). It is the separate Add's sum, bit for bit, made in the
// tile store instead of another pass over the output.
#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "common/sgemm.h"
#include "ref/gemm_ref.h"
#include "ref/matmul_ref.h"
#include "str_cat.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

bool constant_data(const TensorInfo* t) { return t != nullptr && t->is_constant() && t->data != nullptr; }

// MatMul's and Gemm's input 3: true when present and valid.
Expected<bool> check_residual(const NodeView& v, int64_t out_numel) {
  const TensorInfo* r = v.input(3);
  if (r == nullptr) return false;
  if (r->dtype != DType::kFloat32 || r->shape.numel() != out_numel)
    return InvalidModel(cat(v.where(), "the residual (input 4) must be float32 with the output's ", out_numel,
                            " elements, got ", dtype_name(r->dtype), " ", r->shape.to_string()));
  return true;
}

// The reference kernels' residual: the separate Add's arithmetic.
void add_residual(const KernelArgs& a, float* y, int64_t count) {
  const float* r = a.inputs[3].as<const float>();
  for (int64_t i = 0; i < count; ++i) y[i] += r[i];
}

struct MatMulPlan {
  Shape out;  // the whole product; with split, output i has split[i] columns
  MatMulParams p;
  std::vector<int64_t> a_offsets, b_offsets;
  const float* bias = nullptr;  // [N] or nullptr
  std::vector<int64_t> split;   // column widths of the outputs, or empty
  bool residual = false;         // input 3
};

// `split`: at most SgemmColumnWindows::kMax widths > 0 summing to N, one
// per output, and B a constant matrix (a linear layer's weights).
Status check_split(const NodeView& v, MatMulPlan& plan) {
  plan.split = v.node.attr_ints("split");
  const size_t outs = v.outputs.size();
  if (plan.split.empty()) {
    if (outs != 1) return InvalidModel(cat(v.where(), "MatMul has ", outs, " outputs; more than one needs 'split'"));
    return {};
  }
  if (plan.split.size() != outs || outs < 2 || outs > static_cast<size_t>(SgemmColumnWindows::kMax))
    return InvalidModel(cat(v.where(), "'split' has ", plan.split.size(), " widths for ", outs,
                            " outputs; it needs one per output, 2 to ", SgemmColumnWindows::kMax));
  int64_t sum = 0;
  for (int64_t w : plan.split) {
    if (w < 1 || w > plan.p.n) return InvalidModel(cat(v.where(), "'split' width ", w, " is not in 1..N = ", plan.p.n));
    sum += w;
  }
  if (sum != plan.p.n) return InvalidModel(cat(v.where(), "'split' widths sum to ", sum, ", not N = ", plan.p.n));
  const TensorInfo* b = v.input(1);
  if (b->shape.rank != 2 || !constant_data(b) || v.input(0)->shape.rank < 2)
    return InvalidModel(cat(v.where(), "'split' needs a constant 2-D B and an A of rank >= 2, got A ",
                            v.input(0)->shape.to_string(), " and B ", b->shape.to_string(),
                            constant_data(b) ? "" : " (not a constant)"));
  return {};
}

// Output i's shape: the product's, with split[i] columns.
Shape output_shape(const MatMulPlan& plan, size_t i) {
  Shape s = plan.out;
  if (!plan.split.empty()) s[s.rank - 1] = plan.split[i];
  return s;
}

// Copies the column windows (widths `split`) of a [rows, N] product into
// the outputs, all windows of a row block in one pass.
void copy_windows(const std::vector<int64_t>& split, int64_t rows, int64_t n, const float* full,
                  const KernelArgs& a) {
  parallel_for(a.pool, rows, [&](int64_t r0, int64_t r1) {
    int64_t col0 = 0;
    for (size_t i = 0; i < split.size(); ++i) {
      const int64_t w = split[i];
      float* y = a.outputs[i].as<float>();
      for (int64_t r = r0; r < r1; ++r) std::copy_n(full + r * n + col0, w, y + r * w);
      col0 += w;
    }
  });
}

size_t product_bytes(int64_t rows, int64_t n) {
  return (static_cast<size_t>(rows * n) * sizeof(float) + 63) / 64 * 64;
}

Expected<MatMulPlan> plan_matmul(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 4, 1, SgemmColumnWindows::kMax));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"split", AttrType::kInts}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "A"));
  SYNET_RETURN_IF_ERROR(require_float(v, 1, "B"));
  const Shape& as = v.input(0)->shape;
  const Shape& bs = v.input(1)->shape;
  if (as.rank < 1 || bs.rank < 1)
    return InvalidModel(cat(v.where(), "MatMul operands must have rank >= 1, got A ", as.to_string(), " and B ",
                            bs.to_string()));
  // Promote 1-D operands to matrices ([K] -> [1,K] for A, [K,1] for B); the
  // promoted axis is dropped from the output again.
  Shape a = as, b = bs;
  if (as.rank == 1) a = Shape{1, as[0]};
  if (bs.rank == 1) b = Shape{bs[0], 1};
  const int64_t m = a[a.rank - 2], k = a[a.rank - 1], k2 = b[b.rank - 2], n = b[b.rank - 1];
  if (k != k2)
    return InvalidModel(cat(v.where(), "inner dimensions differ: A ", as.to_string(), " has K = ", k, ", B ",
                            bs.to_string(), " has K = ", k2));
  const int ra = a.rank - 2, rb = b.rank - 2;
  const int rbatch = ra > rb ? ra : rb;
  Shape batch;
  batch.rank = rbatch;
  for (int i = 0; i < rbatch; ++i) {
    const int ia = i - (rbatch - ra), ib = i - (rbatch - rb);
    const int64_t da = ia >= 0 ? a[ia] : 1, db = ib >= 0 ? b[ib] : 1;
    if (da != db && da != 1 && db != 1)
      return InvalidModel(cat(v.where(), "batch dimensions of A ", as.to_string(), " and B ", bs.to_string(),
                              " do not broadcast (", da, " vs ", db, " at batch axis ", i, ")"));
    batch[i] = da == 1 ? db : da;
  }
  MatMulPlan plan;
  plan.out = batch;
  if (as.rank != 1) plan.out[plan.out.rank++] = m;
  if (bs.rank != 1) plan.out[plan.out.rank++] = n;
  if (plan.out.rank > kMaxRank)
    return Unsupported(cat(v.where(), "output rank ", plan.out.rank, " exceeds ", kMaxRank));
  SYNET_RETURN_IF_ERROR(check_shape(v, plan.out, "output Y"));
  plan.p.m = m;
  plan.p.n = n;
  plan.p.k = k;
  plan.p.batch = batch.numel();
  SYNET_RETURN_IF_ERROR(check_split(v, plan));
  if (const TensorInfo* bias = v.input(2)) {
    if (bias->dtype != DType::kFloat32 || !constant_data(bias) || bias->shape.rank != 1 || bias->shape[0] != n ||
        bs.rank == 1)
      return InvalidModel(cat(v.where(), "the bias (input 3) must be a constant float32 [N] = [", n,
                              "] with a matrix B, got ", dtype_name(bias->dtype), " ", bias->shape.to_string(),
                              constant_data(bias) ? "" : " (not a constant)"));
    plan.bias = bias->as<float>();
  }
  SYNET_ASSIGN_OR_RETURN(plan.residual, check_residual(v, plan.out.numel()));
  if (!plan.split.empty() && plan.residual)
    return InvalidModel(cat(v.where(), "'split' outputs take no residual (input 4)"));

  // Per-batch matrix offsets; only needed when an operand is broadcast.
  bool a_plain = ra == rbatch, b_plain = rb == rbatch;
  for (int i = 0; i < rbatch; ++i) {
    if (i >= rbatch - ra && a[i - (rbatch - ra)] != batch[i]) a_plain = false;
    if (i >= rbatch - rb && b[i - (rbatch - rb)] != batch[i]) b_plain = false;
  }
  if (!a_plain || !b_plain) {
    plan.a_offsets.resize(static_cast<size_t>(plan.p.batch));
    plan.b_offsets.resize(static_cast<size_t>(plan.p.batch));
    for (int64_t bi = 0; bi < plan.p.batch; ++bi) {
      int64_t rem = bi, oa = 0, ob = 0, sa = m * k, sb = k * n;
      for (int i = rbatch - 1; i >= 0; --i) {
        const int64_t idx = rem % batch[i];
        rem /= batch[i];
        const int ia = i - (rbatch - ra), ib = i - (rbatch - rb);
        if (ia >= 0) {
          if (a[ia] != 1) oa += idx * sa;
          sa *= a[ia];
        }
        if (ib >= 0) {
          if (b[ib] != 1) ob += idx * sb;
          sb *= b[ib];
        }
      }
      plan.a_offsets[static_cast<size_t>(bi)] = oa;
      plan.b_offsets[static_cast<size_t>(bi)] = ob;
    }
  }
  return plan;
}

class MatMulKernel final : public Kernel {
 public:
  explicit MatMulKernel(MatMulPlan plan) : plan_(std::move(plan)) {
    plan_.p.a_offsets = plan_.a_offsets.empty() ? nullptr : plan_.a_offsets.data();
    plan_.p.b_offsets = plan_.b_offsets.empty() ? nullptr : plan_.b_offsets.data();
  }
  const char* name() const override { return "matmul_f32_ref"; }
  // With split, the whole product first, then its windows.
  size_t scratch_bytes() const override {
    return plan_.split.empty() ? 0 : product_bytes(plan_.p.batch * plan_.p.m, plan_.p.n);
  }
  Status run(const KernelArgs& a) override {
    float* y = plan_.split.empty() ? a.outputs[0].as<float>() : static_cast<float*>(a.scratch);
    matmul_f32_ref(plan_.p, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), y, a.pool);
    const int64_t rows = plan_.p.batch * plan_.p.m, n = plan_.p.n;
    if (plan_.bias != nullptr) {
      for (int64_t r = 0; r < rows; ++r)
        for (int64_t j = 0; j < n; ++j) y[r * n + j] += plan_.bias[j];
    }
    if (plan_.residual) add_residual(a, y, rows * n);
    if (!plan_.split.empty()) copy_windows(plan_.split, plan_.p.batch * plan_.p.m, plan_.p.n, y, a);
    return {};
  }

 private:
  MatMulPlan plan_;
};

Expected<GemmParams> parse_gemm(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 4, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"alpha", AttrType::kFloat},
                                        {"beta", AttrType::kFloat},
                                        {"transA", AttrType::kInt},
                                        {"transB", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "A"));
  SYNET_RETURN_IF_ERROR(require_float(v, 1, "B"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 2, "C"));
  GemmParams p;
  for (const char* t : {"transA", "transB"}) {
    const int64_t x = v.node.attr_int(t, 0);
    if (x != 0 && x != 1) return InvalidModel(cat(v.where(), "attribute '", t, "' = ", x, " must be 0 or 1"));
  }
  p.trans_a = v.node.attr_int("transA", 0) == 1;
  p.trans_b = v.node.attr_int("transB", 0) == 1;
  p.alpha = v.node.attr_float("alpha", 1.f);
  p.beta = v.node.attr_float("beta", 1.f);
  const Shape& as = v.input(0)->shape;
  const Shape& bs = v.input(1)->shape;
  if (as.rank != 2 || bs.rank != 2)
    return InvalidModel(cat(v.where(), "A and B must be 2-D, got A ", as.to_string(), " and B ", bs.to_string()));
  p.m = p.trans_a ? as[1] : as[0];
  p.k = p.trans_a ? as[0] : as[1];
  const int64_t kb = p.trans_b ? bs[1] : bs[0];
  p.n = p.trans_b ? bs[0] : bs[1];
  if (kb != p.k)
    return InvalidModel(cat(v.where(), "inner dimensions differ: A ", as.to_string(), " (transA=", p.trans_a,
                            ") has K = ", p.k, ", B ", bs.to_string(), " (transB=", p.trans_b, ") has K = ", kb));
  if (const TensorInfo* c = v.input(2)) {
    const Shape& cs = c->shape;
    // Unidirectional broadcast of C to [M, N].
    int64_t cm = 1, cn = 1;
    if (cs.rank == 1) {
      cn = cs[0];
    } else if (cs.rank == 2) {
      cm = cs[0];
      cn = cs[1];
    } else if (cs.rank != 0) {
      return InvalidModel(cat(v.where(), "C has shape ", cs.to_string(), "; it must broadcast to [", p.m, ", ", p.n,
                              "]"));
    }
    if ((cm != 1 && cm != p.m) || (cn != 1 && cn != p.n))
      return InvalidModel(cat(v.where(), "C has shape ", cs.to_string(), "; it must broadcast to [", p.m, ", ", p.n,
                              "]"));
    p.c_stride_n = cn == 1 ? 0 : 1;
    p.c_stride_m = cm == 1 ? 0 : cn;
  }
  return p;
}

class GemmKernel final : public Kernel {
 public:
  GemmKernel(const GemmParams& p, bool residual) : p_(p), residual_(residual) {}
  const char* name() const override { return "gemm_f32_ref"; }
  Status run(const KernelArgs& a) override {
    const float* c = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    gemm_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), c, y, a.pool);
    if (residual_) add_residual(a, y, p_.m * p_.n);
    return {};
  }

 private:
  GemmParams p_;
  bool residual_;
};

// Y[M, N] = A[M, K] · B[K, N] (+ epilogue) with B a constant packed once in
// create(); A is packed block by block per run into scratch. Serves MatMul
// with a 2-D constant B (A's batch dims fold into M) and Gemm with constant B.
class PackedBGemmKernel final : public Kernel {
 public:
  PackedBGemmKernel(const char* op, const SgemmPlan& plan, AlignedFloats b, bool trans_a, int64_t lda)
      : plan_(plan), b_(std::move(b)), trans_a_(trans_a), lda_(lda), name_(std::string(op) + "__" + plan.uk.name) {}
  // Epilogue pieces known at create(): Gemm's C folded into a column bias.
  std::vector<float> col_bias;
  bool c_is_residual = false;  // Gemm: input 2 is a full [M, N] C added as is
  bool residual_input = false;  // input 3 (never with c_is_residual)
  // MatMul's split outputs (set_split): stored as windows straight from the
  // tiles when every window but the last is whole NR panels, else through
  // the whole product in scratch.
  void set_split(const MatMulPlan& plan) {
    split_ = plan.split;
    windows_.count = static_cast<int>(plan.split.size());
    for (int i = 0; i < windows_.count; ++i) {
      windows_.col0[i + 1] = windows_.col0[i] + plan.split[static_cast<size_t>(i)];
      windows_.ld[i] = plan.split[static_cast<size_t>(i)];
    }
    direct_ = sgemm_windows_fit(plan_, windows_);
  }

  size_t scratch_bytes() const override {
    return plan_.scratch_bytes() + (split_.empty() || direct_ ? 0 : product_bytes(plan_.m, plan_.n));
  }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    SgemmEpilogue ep;
    if (!col_bias.empty()) ep.col_bias = col_bias.data();
    if (c_is_residual || residual_input) {
      ep.residual = a.inputs[c_is_residual ? 2 : 3].as<const float>();
      ep.ld_residual = plan_.n;
    }
    SgemmOperand av{a.inputs[0].as<const float>(), lda_, trans_a_, false};
    SgemmOperand bv{b_.data(), 0, false, true};
    if (split_.empty()) {
      sgemm_run(plan_, av, bv, a.outputs[0].as<float>(), plan_.n, ep, a.scratch, a.pool);
    } else if (direct_) {
      SgemmColumnWindows w = windows_;
      for (int i = 0; i < w.count; ++i) w.data[i] = a.outputs[static_cast<size_t>(i)].as<float>();
      sgemm_run_windows(plan_, av, bv, w, ep, a.scratch, a.pool);
    } else {
      auto* full = reinterpret_cast<float*>(static_cast<std::byte*>(a.scratch) + plan_.scratch_bytes());
      sgemm_run(plan_, av, bv, full, plan_.n, ep, a.scratch, a.pool);
      copy_windows(split_, plan_.m, plan_.n, full, a);
    }
    return {};
  }

 private:
  SgemmPlan plan_;
  AlignedFloats b_;
  bool trans_a_;
  int64_t lda_;
  std::string name_;
  std::vector<int64_t> split_;  // MatMul's output widths, or empty
  SgemmColumnWindows windows_;
  bool direct_ = false;
};

// Y[b] = A · B[b] with A a constant 2-D matrix shared by every batch item:
// the PSP head's adaptive pooling multiplies each of 2048 channels' [30, 6]
// map by a [6, 30] pooling matrix. A is packed once; each batch item is one
// small packed GEMM on the thread that owns it (the reference loop ran its
// 6-wide rows at 6 GFLOP/s).
class ConstantAMatMulKernel final : public Kernel {
 public:
  ConstantAMatMulKernel(MatMulPlan plan, const SgemmPlan& gp, AlignedFloats a, int threads)
      : plan_(std::move(plan)), gp_(gp), a_(std::move(a)), threads_(std::max(1, threads)),
        name_(std::string("matmul_f32_const_a__") + gp.uk.name) {}
  size_t scratch_bytes() const override { return sgemm_slot_bytes(gp_) * static_cast<size_t>(threads_); }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& args) override {
    const MatMulParams& p = plan_.p;
    const float* b = args.inputs[1].as<const float>();
    float* y = args.outputs[0].as<float>();
    const int64_t m_panels = (p.m + gp_.uk.mr - 1) / gp_.uk.mr, n_panels = (p.n + gp_.uk.nr - 1) / gp_.uk.nr;
    const size_t slot_bytes = sgemm_slot_bytes(gp_);
    const SgemmOperand a{a_.data(), 0, false, true};
    const int t_count = std::max(1, std::min(threads_, args.pool != nullptr ? args.pool->num_threads() : 1));
    parallel_for(args.pool, t_count, [&](int64_t t0, int64_t t1) {
      for (int64_t t = t0; t < t1; ++t) {
        auto* slot = static_cast<std::byte*>(args.scratch) + static_cast<size_t>(t) * slot_bytes;
        for (int64_t bi = p.batch * t / t_count; bi < p.batch * (t + 1) / t_count; ++bi) {
          const int64_t ob = plan_.b_offsets.empty() ? bi * p.k * p.n : plan_.b_offsets[static_cast<size_t>(bi)];
          const SgemmOperand bv{b + ob, p.n, false, false};
          sgemm_run_range(gp_, a, bv, y + bi * p.m * p.n, p.n, SgemmEpilogue{}, slot, 0, m_panels, 0, n_panels);
        }
      }
    });
    return {};
  }

 private:
  MatMulPlan plan_;
  SgemmPlan gp_;
  AlignedFloats a_;
  int threads_;
  std::string name_;
};

// The same product when each item is narrower than a panel (the PSP's
// 6-wide maps, where a 48-wide panel per item was 87 % padding and the 2048
// small GEMMs took 0.5-0.8 ms): the batch folds into N. Column b * n + j of
// one [m, batch * n] GEMM is column j of item b, gathered straight into the
// B panels by the packer; the result is then scattered to [batch, m, n].
// Every output is the same k-ordered sum by the same micro-kernel.
class FoldedConstantAMatMulKernel final : public Kernel {
 public:
  FoldedConstantAMatMulKernel(MatMulPlan plan, const SgemmPlan& gp, AlignedFloats a)
      : plan_(std::move(plan)), gp_(gp), a_(std::move(a)),
        name_(std::string("matmul_f32_const_a_folded__") + gp.uk.name) {}
  size_t scratch_bytes() const override { return result_bytes() + gp_.scratch_bytes(); }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& args) override {
    const MatMulParams& p = plan_.p;
    float* folded = static_cast<float*>(args.scratch);
    const Gather g{this, args.inputs[1].as<const float>()};
    SgemmOperand b;
    b.pack_b = &Gather::pack;
    b.pack_ctx = &g;
    const SgemmOperand a{a_.data(), 0, false, true};
    sgemm_run(gp_, a, b, folded, gp_.n, SgemmEpilogue{}, static_cast<std::byte*>(args.scratch) + result_bytes(),
              args.pool);
    float* y = args.outputs[0].as<float>();
    parallel_for(args.pool, p.batch, [&](int64_t b0, int64_t b1) {
      for (int64_t bi = b0; bi < b1; ++bi)
        for (int64_t i = 0; i < p.m; ++i)
          std::copy_n(folded + i * gp_.n + bi * p.n, p.n, y + (bi * p.m + i) * p.n);
    });
    return {};
  }

 private:
  struct Gather {
    const FoldedConstantAMatMulKernel* self;
    const float* b;
    static void pack(const void* ctx, int64_t col0, int64_t k0, int64_t kc, int nr, float* dst) {
      const auto& g = *static_cast<const Gather*>(ctx);
      const MatMulParams& p = g.self->plan_.p;
      const std::vector<int64_t>& offs = g.self->plan_.b_offsets;
      // Each column's source at row k0 (nullptr: past the last column); then
      // the panel fills row by row, so its writes are contiguous.
      constexpr int kChunk = 64;  // columns per pass (every kernel set's NR is at most 48)
      for (int c = 0; c < nr; c += kChunk) {
        const float* src[kChunk];
        const int width = std::min(nr - c, kChunk);
        for (int jj = 0; jj < width; ++jj) {
          const int64_t col = col0 + c + jj, bi = col / p.n, j = col % p.n;
          src[jj] = col >= p.batch * p.n ? nullptr
                                         : g.b + (offs.empty() ? bi * p.k * p.n : offs[static_cast<size_t>(bi)]) +
                                               k0 * p.n + j;
        }
        for (int64_t kk = 0; kk < kc; ++kk)
          for (int jj = 0; jj < width; ++jj) dst[kk * nr + c + jj] = src[jj] != nullptr ? src[jj][kk * p.n] : 0.f;
      }
    }
  };
  size_t result_bytes() const {
    return (static_cast<size_t>(plan_.p.m * gp_.n) * sizeof(float) + 63) / 64 * 64;
  }

  MatMulPlan plan_;
  SgemmPlan gp_;
  AlignedFloats a_;
  std::string name_;
};


}  // namespace

Status matmul_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(MatMulPlan plan, plan_matmul(v));
  for (size_t i = 0; i < v.outputs.size(); ++i) set_output(v, i, DType::kFloat32, output_shape(plan, i));
  return {};
}

Expected<std::unique_ptr<Kernel>> matmul_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(MatMulPlan plan, plan_matmul(v));
  const TensorInfo* b = v.input(1);
  if (config.isa != IsaLevel::kScalar && b->shape.rank == 2 && constant_data(b) && plan.p.n > 1) {
    // B is shared by every batch item, so A's batch dims fold into M.
    const int64_t m = plan.p.batch * plan.p.m, n = plan.p.n, k = plan.p.k;
    const SgemmPlan gp = sgemm_plan_linear(config.isa, config.cpu, m, n, k, config.num_threads);
    AlignedFloats packed(gp.packed_b_floats());
    sgemm_pack_b(gp, b->as<float>(), n, false, 1.f, packed.data());
    auto kernel = std::make_unique<PackedBGemmKernel>("matmul_f32", gp, std::move(packed), false, k);
    if (plan.bias != nullptr) kernel->col_bias.assign(plan.bias, plan.bias + n);
    if (!plan.split.empty()) kernel->set_split(plan);
    kernel->residual_input = plan.residual;
    return std::unique_ptr<Kernel>(std::move(kernel));
  }
  // The paths below have no epilogue and no split outputs.
  if (plan.bias != nullptr || !plan.split.empty() || plan.residual)
    return make_kernel<MatMulKernel>(std::move(plan));
  const TensorInfo* a = v.input(0);
  if (config.isa != IsaLevel::kScalar && a->shape.rank == 2 && constant_data(a) && plan.p.batch > 1 &&
      plan.p.n < sgemm_ukernel(config.isa).nr) {
    const SgemmPlan gp =
        sgemm_plan(config.isa, config.cpu, plan.p.m, plan.p.batch * plan.p.n, plan.p.k, config.num_threads);
    AlignedFloats packed(gp.packed_a_floats());
    sgemm_pack_a(gp, a->as<float>(), plan.p.k, false, packed.data());
    return make_kernel<FoldedConstantAMatMulKernel>(std::move(plan), gp, std::move(packed));
  }
  if (config.isa != IsaLevel::kScalar && a->shape.rank == 2 && constant_data(a) && plan.p.batch > 1) {
    const SgemmPlan gp = sgemm_plan(config.isa, config.cpu, plan.p.m, plan.p.n, plan.p.k, 1);
    AlignedFloats packed(gp.packed_a_floats());
    sgemm_pack_a(gp, a->as<float>(), plan.p.k, false, packed.data());
    return make_kernel<ConstantAMatMulKernel>(std::move(plan), gp, std::move(packed), config.num_threads);
  }
  return make_kernel<MatMulKernel>(std::move(plan));
}

uint64_t matmul_macs(const NodeView& v) {
  const TensorInfo* a = v.input(0);
  if (a == nullptr || a->shape.rank < 1) return 0;
  const int64_t k = a->shape[a->shape.rank - 1];
  if (v.outputs.size() > 1) {  // split outputs: the whole product's elements
    uint64_t sum = 0;
    for (size_t i = 0; i < v.outputs.size(); ++i)
      if (v.outputs[i] != nullptr) sum += static_cast<uint64_t>(std::max<int64_t>(v.outputs[i]->shape.numel(), 0));
    return mul_macs({static_cast<int64_t>(sum), k});
  }
  return mul_macs({static_cast<int64_t>(output_numel_macs(v)), k});
}

Status gemm_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(GemmParams p, parse_gemm(v));
  SYNET_RETURN_IF_ERROR(check_shape(v, Shape{p.m, p.n}, "output Y"));
  SYNET_RETURN_IF_ERROR(check_residual(v, p.m * p.n).status());
  set_output(v, 0, DType::kFloat32, Shape{p.m, p.n});
  return {};
}

Expected<std::unique_ptr<Kernel>> gemm_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(GemmParams p, parse_gemm(v));
  SYNET_ASSIGN_OR_RETURN(bool residual, check_residual(v, p.m * p.n));
  const TensorInfo* b = v.input(1);
  const TensorInfo* c = v.input(2);
  // C as a fused epilogue: a constant row vector (or scalar) becomes a column
  // bias pre-scaled by beta; a full [M, N] C with beta = 1 is a residual.
  const bool c_bias = c != nullptr && p.beta != 0.f && p.c_stride_m == 0 && constant_data(c);
  const bool c_full = c != nullptr && p.beta == 1.f && p.c_stride_m == p.n && p.c_stride_n == 1;
  // The epilogue has one residual: a full C and input 3 together run the reference.
  const bool c_ok = c == nullptr || p.beta == 0.f || c_bias || (c_full && !residual);
  if (config.isa != IsaLevel::kScalar && constant_data(b) && c_ok && p.n > 1) {
    const SgemmPlan gp = sgemm_plan_linear(config.isa, config.cpu, p.m, p.n, p.k, config.num_threads);
    AlignedFloats packed(gp.packed_b_floats());
    // B is [K, N], or [N, K] with transB; alpha folds into the packed copy.
    sgemm_pack_b(gp, b->as<float>(), b->shape[1], p.trans_b, p.alpha, packed.data());
    const int64_t lda = v.input(0)->shape[1];
    auto kernel = std::make_unique<PackedBGemmKernel>("gemm_f32", gp, std::move(packed), p.trans_a, lda);
    if (c_bias) {
      kernel->col_bias.resize(static_cast<size_t>(p.n));
      for (int64_t j = 0; j < p.n; ++j)
        kernel->col_bias[static_cast<size_t>(j)] = p.beta * c->as<float>()[j * p.c_stride_n];
    } else if (c_full && p.beta != 0.f) {
      kernel->c_is_residual = true;
    }
    kernel->residual_input = residual;
    return std::unique_ptr<Kernel>(std::move(kernel));
  }
  return make_kernel<GemmKernel>(p, residual);
}

uint64_t gemm_macs(const NodeView& v) {
  const TensorInfo* a = v.input(0);
  if (a == nullptr || a->shape.rank != 2) return 0;
  const int64_t k = v.node.attr_int("transA", 0) == 1 ? a->shape[0] : a->shape[1];
  return mul_macs({static_cast<int64_t>(output_numel_macs(v)), k});
}

}  // namespace synet::compute
