#include "common/resize_conv.h"

#include <algorithm>

#include "common/vecops.h"
#include "thread_pool.h"

namespace synet {

namespace {

size_t round16(int64_t n) { return static_cast<size_t>((n + 15) / 16 * 16); }

// The samples one output element sums: source rows s[k] with weights w[k].
// write() forms d[0, n) = sum_k w[k] · s[k][0, n) in blocks held in
// registers, so d is written once instead of once per term (d is up to a
// [40][512] row, from L2).
template <int kMax>
struct TermList {
  const float* s[kMax];
  float w[kMax];
  int n = 0;

  // The samples of entry e (output position x tap) of an axis table; src_of
  // maps a source index to its row.
  template <class Terms, class SrcOf>
  void add(const Terms& a, size_t e, SrcOf src_of) {
    for (int32_t k = a.begin[e]; k < a.begin[e + 1]; ++k) {
      s[n] = src_of(a.terms[static_cast<size_t>(k)].src);
      w[n++] = a.terms[static_cast<size_t>(k)].w;
    }
  }

  void write(float* d, int64_t len) const {
    constexpr int64_t kBlock = 16;
    int64_t j = 0;
    for (; j + kBlock <= len; j += kBlock) {
      float acc[kBlock] = {};
      for (int k = 0; k < n; ++k)
        for (int64_t l = 0; l < kBlock; ++l) acc[l] += w[k] * s[k][j + l];
      for (int64_t l = 0; l < kBlock; ++l) d[j + l] = acc[l];
    }
    for (; j < len; ++j) {
      float acc = 0.f;
      for (int k = 0; k < n; ++k) acc += w[k] * s[k][j];
      d[j] = acc;
    }
  }
};

}  // namespace

ResizeConv::AxisTerms ResizeConv::make_terms(const ResizeAxisTable& t, int64_t out, int64_t taps, int64_t stride,
                                             int64_t dilation, int64_t pad, int64_t resized) {
  AxisTerms a;
  a.begin.reserve(static_cast<size_t>(out * taps + 1));
  for (int64_t o = 0; o < out; ++o)
    for (int64_t k = 0; k < taps; ++k) {
      a.begin.push_back(static_cast<int32_t>(a.terms.size()));
      const int64_t r = o * stride - pad + k * dilation;
      if (r < 0 || r >= resized) continue;  // the convolution's zero padding
      const auto ri = static_cast<size_t>(r);
      const auto i0 = static_cast<int32_t>(t.i0[ri]), i1 = static_cast<int32_t>(t.i1[ri]);
      const float w1 = t.w1[ri];
      // Resize computes s0 + (s1 - s0) * w1: exactly s0 when the neighbours
      // coincide (an edge, or nearest mode) or w1 is 0.
      if (i0 == i1 || w1 == 0.f) {
        a.terms.push_back({i0, 1.f});
      } else {
        a.terms.push_back({i0, 1.f - w1});
        a.terms.push_back({i1, w1});
      }
    }
  a.begin.push_back(static_cast<int32_t>(a.terms.size()));
  return a;
}

ResizeConv::ResizeConv(const ResizeConvParams& p, const float* w, IsaLevel isa, const CpuFeatures* cpu, int threads)
    : p_(p), threads_(std::max(1, threads)) {
  const ConvParams& c = p.conv;
  const int64_t taps = c.kernel_h * c.kernel_w, hw = p.in_h * p.in_w, to = taps * c.out_c;
  plan_ = sgemm_plan(isa, cpu, hw, to, c.in_c, threads_);
  // B[ci][t·O + o] = W[o][ci][t]: the GEMM's columns are tap-major.
  std::vector<float> b(static_cast<size_t>(c.in_c * to));
  for (int64_t o = 0; o < c.out_c; ++o)
    for (int64_t ci = 0; ci < c.in_c; ++ci)
      for (int64_t t = 0; t < taps; ++t)
        b[static_cast<size_t>(ci * to + t * c.out_c + o)] = w[(o * c.in_c + ci) * taps + t];
  packed_w_ = AlignedFloats(plan_.packed_b_floats());
  sgemm_pack_b(plan_, b.data(), to, false, 1.f, packed_w_.data());
  init_sampling(p, isa);
  gemm_bytes_ = (plan_.scratch_bytes() + 63) / 64 * 64;
}

ResizeConv::ResizeConv(const ResizeConvParams& p, const int8_t* w, const float* scale, int32_t x_zp, IsaLevel isa,
                       const CpuFeatures* cpu, int threads)
    : p_(p), threads_(std::max(1, threads)) {
  const ConvParams& c = p.conv;
  const int64_t taps = c.kernel_h * c.kernel_w, hw = p.in_h * p.in_w, to = taps * c.out_c;
  qplan_ = qlinear_plan(isa, cpu, hw, to, c.in_c, threads_);
  // Rows (features) t·O + o = W[o][·][t], each scaled by its output channel's scale.
  std::vector<int8_t> wf(static_cast<size_t>(to * c.in_c));
  q_scale_.resize(static_cast<size_t>(to));
  for (int64_t t = 0; t < taps; ++t)
    for (int64_t o = 0; o < c.out_c; ++o) {
      q_scale_[static_cast<size_t>(t * c.out_c + o)] = scale[o];
      for (int64_t ci = 0; ci < c.in_c; ++ci)
        wf[static_cast<size_t>((t * c.out_c + o) * c.in_c + ci)] = w[(o * c.in_c + ci) * taps + t];
    }
  qweights_ = qlinear_pack_weights(qplan_, wf.data(), c.in_c, x_zp);
  init_sampling(p, isa);
  xt_bytes_ = static_cast<size_t>((hw * c.in_c + 63) / 64 * 64);
  gemm_bytes_ = (qlinear_scratch_bytes(qplan_) + 63) / 64 * 64;
  name_ = "resize_conv_u8";
}

void ResizeConv::init_sampling(const ResizeConvParams& p, IsaLevel isa) {
  const ConvParams& c = p.conv;
  rows_ = make_terms(*p.rows, c.out_h, c.kernel_h, c.stride_h, c.dilation_h, c.pad_top, c.in_h);
  cols_ = make_terms(*p.cols, c.out_w, c.kernel_w, c.stride_w, c.dilation_w, c.pad_left, c.in_w);
  p_.rows = p_.cols = nullptr;
  vec_ = vec_ops(isa);
  q_floats_ = round16(p.in_h * p.in_w * c.kernel_h * c.kernel_w * c.out_c);
  g_floats_ = round16(c.kernel_w * p.in_w * c.out_c);
  z_floats_ = round16(c.out_w * c.out_c);
}

size_t ResizeConv::scratch_bytes() const {
  return (q_floats_ + static_cast<size_t>(threads_) * (g_floats_ + z_floats_)) * sizeof(float) + xt_bytes_ +
         gemm_bytes_;
}

// At most two samples per tap along an axis.
static_assert(ResizeConv::kMaxKernel * 2 == ResizeConv::kMaxTerms);

void ResizeConv::run(const float* x, const float* residual, float* y, void* scratch, ThreadPool* pool) const {
  const ConvParams& c = p_.conv;
  const int64_t to = c.kernel_h * c.kernel_w * c.out_c, hw = p_.in_h * p_.in_w, y_item = c.out_c * c.out_h * c.out_w;
  float* q = static_cast<float*>(scratch);
  void* gemm = q + q_floats_ + static_cast<size_t>(threads_) * (g_floats_ + z_floats_);
  const SgemmOperand b{packed_w_.data(), 0, false, true};
  for (int64_t n = 0; n < c.batch; ++n) {
    // (1) Q[pix][t·O + o] = sum_ci P[ci][pix] · W[o][ci][t]; A = Pᵀ, P being [C][h·w].
    const SgemmOperand a{x + n * c.in_c * hw, hw, true, false};
    sgemm_run(plan_, a, b, q, to, SgemmEpilogue{}, gemm, pool);
    sample(q, residual != nullptr ? residual + n * y_item : nullptr, y + n * y_item, q + q_floats_, pool);
  }
}

void ResizeConv::run_u8(const uint8_t* x, const float* residual, float* y, void* scratch, ThreadPool* pool) const {
  const ConvParams& c = p_.conv;
  const int64_t to = c.kernel_h * c.kernel_w * c.out_c, hw = p_.in_h * p_.in_w, y_item = c.out_c * c.out_h * c.out_w;
  float* q = static_cast<float*>(scratch);
  auto* xt = reinterpret_cast<uint8_t*>(q + q_floats_ + static_cast<size_t>(threads_) * (g_floats_ + z_floats_));
  void* gemm = xt + xt_bytes_;
  QgemmEpilogue ep;
  ep.out = QOutType::kF32;
  ep.c = q;
  ep.ldc = to;
  ep.scale = q_scale_.data();
  for (int64_t n = 0; n < c.batch; ++n) {
    // (1) The same Q from P8 (token-major: [pix][C], a transpose of the tiny
    // map) and the int8 weights, in int32, scaled per column.
    const uint8_t* xn = x + n * c.in_c * hw;
    for (int64_t pix = 0; pix < hw; ++pix)
      for (int64_t ci = 0; ci < c.in_c; ++ci) xt[pix * c.in_c + ci] = xn[ci * hw + pix];
    qlinear_run(qplan_, qweights_.view, xt, c.in_c, ep, gemm, pool);
    sample(q, residual != nullptr ? residual + n * y_item : nullptr, y + n * y_item, q + q_floats_, pool);
  }
}

void ResizeConv::sample(const float* q, const float* rn, float* yn, float* slots, ThreadPool* pool) const {
  const ConvParams& c = p_.conv;
  const int64_t oc = c.out_c, kh = c.kernel_h, kw = c.kernel_w, to = kh * kw * oc;
  const int64_t in_w = p_.in_w, wo = c.out_w, ho = c.out_h, plane = ho * wo;
  const int64_t t_count = threads_;
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      float* g = slots + static_cast<size_t>(t) * (g_floats_ + z_floats_);
      float* z = g + g_floats_;
      for (int64_t yo = ho * t / t_count; yo < ho * (t + 1) / t_count; ++yo) {
        // (2) The rows first, on the small map: g[tx][j][o] = sum_ty sum_(i, wy) wy ·
        // Q[i·in_w + j][(ty·kw + tx)·O + o], small enough to stay in L1 for (3).
        for (int64_t tx = 0; tx < kw; ++tx)
          for (int64_t j = 0; j < in_w; ++j) {
            TermList<kMaxTerms> sum;
            for (int64_t ty = 0; ty < kh; ++ty)
              sum.add(rows_, static_cast<size_t>(yo * kh + ty),
                      [&](int32_t i) { return q + (i * in_w + j) * to + (ty * kw + tx) * oc; });
            sum.write(g + (tx * in_w + j) * oc, oc);
          }
        // (3) Then the columns: z[xo][o] = sum_tx sum_(j, wx) wx · g[tx][j][o].
        for (int64_t xo = 0; xo < wo; ++xo) {
          TermList<kMaxTerms> sum;
          for (int64_t tx = 0; tx < kw; ++tx)
            sum.add(cols_, static_cast<size_t>(xo * kw + tx), [&](int32_t j) { return g + (tx * in_w + j) * oc; });
          sum.write(z + xo * oc, oc);
        }
        // (4) Into NCHW with the residual.
        const float* r = rn != nullptr ? rn + yo * wo : nullptr;
        float* dst = yn + yo * wo;
        if (vec_ != nullptr) {
          vec_->transpose_act(z, oc, wo, r, dst, plane, ConvActivation::kNone, 0.f, 0.f, 0, oc);
        } else {
          for (int64_t o = 0; o < oc; ++o)
            for (int64_t xo = 0; xo < wo; ++xo)
              dst[o * plane + xo] = z[xo * oc + o] + (r != nullptr ? r[o * plane + xo] : 0.f);
        }
      }
    }
  });
}

}  // namespace synet
