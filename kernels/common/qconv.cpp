#include "common/qconv.h"

#include <algorithm>

#include "common/qconv_im2col.h"
#include "common/qconv_s2d.h"
#include "common/qdepthwise.h"
#include "ref/qconv_ref.h"
#include "ref/qwindow_ref.h"
#include "str_cat.h"
#include "thread_pool.h"

namespace synet {

namespace {

// Largest exact reduction: 255 * 128 * K < 2^31.
constexpr int64_t kMaxK = 65000;

const char* algo_name(QConvAlgo a) {
  switch (a) {
    case QConvAlgo::kPointwise: return "qconv_1x1";
    case QConvAlgo::kImplicit: return "qconv_implicit";
    case QConvAlgo::kDepthwise: return "qconv_dw3x3";
    case QConvAlgo::kSpaceToDepth: return "qconv_s2d";
  }
  return "qconv";
}

// The epilogue of image n, group g: rows from output channel g * ocg on.
QgemmEpilogue group_epilogue(const ConvParams& p, const QgemmEpilogue& ep, int64_t n, int64_t g) {
  QgemmEpilogue e = qconv_image_epilogue(p, ep, n);
  const int64_t ocg = p.out_c / p.group, rows = g * ocg;
  const size_t elem = ep.out == QOutType::kF32 ? sizeof(float) : 1;
  e.c = static_cast<std::byte*>(e.c) + static_cast<size_t>(rows * e.ldc) * elem;
  if (e.residual != nullptr) e.residual += rows * e.ld_residual;
  e.scale += rows;
  if (e.bias != nullptr) e.bias += rows;
  return e;
}

// OIHW weights [out_c][cin][taps] -> [out_c][taps][cin]: the implicit GEMM's
// K order is (kh, kw, c) (common/qconv_im2col.h).
std::vector<int8_t> tap_major(const int8_t* w, int64_t out_c, int64_t cin, int64_t taps) {
  const int64_t k = cin * taps;
  std::vector<int8_t> out(static_cast<size_t>(out_c * k));
  for (int64_t o = 0; o < out_c; ++o)
    for (int64_t ci = 0; ci < cin; ++ci)
      for (int64_t t = 0; t < taps; ++t) out[static_cast<size_t>(o * k + t * cin + ci)] = w[o * k + ci * taps + t];
  return out;
}

}  // namespace

size_t QConv::scratch_bytes() const {
  if (algo == QConvAlgo::kDepthwise) return qdepthwise3x3_scratch_bytes(p, threads);
  // kSpaceToDepth: the rearranged image after the GEMM's scratch, which must stay 64-byte aligned.
  if (algo == QConvAlgo::kSpaceToDepth) return (plan.scratch_bytes() + 63) / 64 * 64 + qconv_s2d_bytes(p);
  return plan.scratch_bytes();
}

std::string QConv::name() const {
  if (algo == QConvAlgo::kDepthwise) return algo_name(algo);
  return std::string(algo_name(algo)) + "/" + plan.uk.name;
}

Status qconv_create(const ConvParams& p, const int8_t* w, int32_t in_zp, IsaLevel isa, const CpuFeatures* cpu,
                    int num_threads, QConv* out, bool allow_dot) {
  if (p.group < 1 || p.in_c % p.group != 0 || p.out_c % p.group != 0)
    return InvalidArgument(cat("int8 conv: channels ", p.in_c, " -> ", p.out_c, " not divisible by group ",
                                   p.group));
  if (in_zp < 0 || in_zp > 255) return InvalidArgument(cat("int8 conv: input zero point ", in_zp));
  const int64_t icg = p.in_c / p.group, ocg = p.out_c / p.group;
  const int64_t k = icg * p.kernel_h * p.kernel_w;
  if (k > kMaxK)
    return Unsupported(cat("int8 conv: reduction of ", k, " products exceeds the exact int32 range (", kMaxK,
                               ")"));
  QConv c;
  c.p = p;
  c.in_zp = in_zp;
  c.threads = std::max(1, num_threads);
  const bool depthwise = p.group == p.in_c && p.group == p.out_c && p.kernel_h == 3 && p.kernel_w == 3;
  const bool pointwise = conv_is_pointwise(p);
  if (depthwise) {
    c.algo = QConvAlgo::kDepthwise;
    c.dw_weights.assign(w, w + p.out_c * 9);
    c.epilogue = qgemm_ukernel(isa, cpu, allow_dot).epilogue;
    c.dw_channel = qdepthwise_channel(isa);
    *out = std::move(c);
    return Status::Ok();
  }
  if (qconv_s2d_eligible(p)) {
    c.algo = QConvAlgo::kSpaceToDepth;
    c.s2d = qconv_s2d_params(p);
    const std::vector<int8_t> w2 = qconv_s2d_weights(p, w);
    const int64_t taps = c.s2d.kernel_h * c.s2d.kernel_w, k2 = c.s2d.in_c * taps;
    c.plan = qgemm_plan(isa, cpu, p.out_c, c.s2d.out_h * c.s2d.out_w, k2, c.threads, allow_dot);
    const std::vector<int8_t> w_tap = tap_major(w2.data(), p.out_c, c.s2d.in_c, taps);
    c.weights.push_back(qgemm_pack_weights(c.plan, w_tap.data(), k2, in_zp));
    *out = std::move(c);
    return Status::Ok();
  }
  c.algo = pointwise ? QConvAlgo::kPointwise : QConvAlgo::kImplicit;
  c.plan = qgemm_plan(isa, cpu, ocg, p.out_h * p.out_w, k, c.threads, allow_dot);
  const std::vector<int8_t> w_tap = tap_major(w, p.out_c, icg, p.kernel_h * p.kernel_w);
  c.weights.reserve(static_cast<size_t>(p.group));
  for (int64_t g = 0; g < p.group; ++g)
    c.weights.push_back(qgemm_pack_weights(c.plan, w_tap.data() + g * ocg * k, k, in_zp));
  *out = std::move(c);
  return Status::Ok();
}

void qconv_run(const QConv& conv, const uint8_t* x, const QgemmEpilogue& ep, void* scratch, ThreadPool* pool) {
  const ConvParams& p = conv.p;
  if (conv.algo == QConvAlgo::kDepthwise) {
    qdepthwise3x3_run(p, x, conv.in_zp, conv.dw_weights.data(), ep, conv.dw_channel, conv.epilogue, conv.threads,
                      scratch, pool);
    return;
  }
  const int64_t icg = p.in_c / p.group;
  const int64_t plane = p.in_h * p.in_w;
  if (conv.algo == QConvAlgo::kSpaceToDepth) {
    const ConvParams& q = conv.s2d;
    auto* xs = static_cast<uint8_t*>(scratch) + (conv.plan.scratch_bytes() + 63) / 64 * 64;
    for (int64_t n = 0; n < p.batch; ++n) {
      qconv_s2d_input(p, x + n * p.in_c * plane, static_cast<uint8_t>(conv.in_zp), xs, pool);
      QIm2colSource src{&q, xs, static_cast<uint8_t>(conv.in_zp)};
      const QgemmWindowB win = qwindow_of(q, xs, static_cast<uint8_t>(conv.in_zp));
      QgemmB b;
      b.pack = qim2col_pack_rows;
      b.pack_ctx = &src;
      b.window = &win;
      qgemm_run(conv.plan, conv.weights[0], b, qconv_image_epilogue(p, ep, n), scratch, pool);
    }
    return;
  }
  for (int64_t n = 0; n < p.batch; ++n)
    for (int64_t g = 0; g < p.group; ++g) {
      const uint8_t* xg = x + (n * p.in_c + g * icg) * plane;
      const QgemmEpilogue e = group_epilogue(p, ep, n, g);
      QIm2colSource src{&p, xg, static_cast<uint8_t>(conv.in_zp)};
      QgemmWindowB win;
      QgemmB b;
      if (conv.algo == QConvAlgo::kPointwise) {
        b.data = xg;
        b.ld = plane;
      } else {
        b.pack = qim2col_pack_rows;
        b.pack_ctx = &src;
        if (qwindow_eligible(p)) {
          win = qwindow_of(p, xg, static_cast<uint8_t>(conv.in_zp));
          b.window = &win;
        }
      }
      qgemm_run(conv.plan, conv.weights[static_cast<size_t>(g)], b, e, scratch, pool);
    }
}

}  // namespace synet
