// INT8 linear layer in the token-major layout of transformer activations:
//   Y[t][f] = requant( sum_k (X[t][k] - zx) * W[f][k] )      (ref: qlinear_ref)
// X [tokens, K] uint8, W [features, K] int8 (ONNX MatMul / Gemm weights, as
// [out, in]), Y [tokens, features] with scale / bias / correction per feature.
// The QGEMM micro-kernels with the roles swapped (QgemmUkernel::fn_linear):
// the weights are the B panels, packed once, and the activations the A panels,
// packed per run one MR-token panel and K block at a time; the zero-point
// correction (a_bias - zx) * sum_k W[f][k] is per column. Blocking, threads
// and exactness are those of common/qgemm.h; threads split tokens (so no two
// pack the same activations) unless there are fewer token panels than threads.
#pragma once

#include <cstddef>
#include <cstdint>

#include "common/qgemm.h"

namespace synet {

// Packed "weights" (B panels) and their per-column zero-point correction.
struct QlinearWeightsView {
  const std::byte* packed = nullptr;    // ceil(F/NR) panels of [K/4][NR][4] int8
  const int32_t* col_offset = nullptr;  // [ceil(F/NR) * NR]
};

// Owned storage, for constant weights packed once at load.
struct QlinearWeights {
  AlignedBytes storage;  // qlinear_packed_bytes(plan)
  QlinearWeightsView view;
};

// m = tokens, n = features (the plan's M and N).
QgemmPlan qlinear_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t tokens, int64_t features, int64_t k,
                       int num_threads, bool allow_dot = true);

// W: [features, ldw] int8 (element (f, k) at w[f*ldw + k]), or with trans_w
// [K, ldw] (element (f, k) at w[k*ldw + f]). x_zp: the activations' zero point.
QlinearWeights qlinear_pack_weights(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t x_zp,
                                    bool trans_w = false);

// The same into caller memory (64-byte aligned, qlinear_packed_bytes(plan)),
// without allocating: for a second operand that is itself an activation —
// attention's K in Q·Kᵀ (trans_w = false) or V in P·V (trans_w = true) —
// packed per run into the scratch. The parallel split of the packing is the
// caller's (it is O(F·K), the product O(T·F·K)).
size_t qlinear_packed_bytes(const QgemmPlan& plan);
QlinearWeightsView qlinear_pack_weights_into(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t x_zp,
                                             bool trans_w, void* dst);

size_t qlinear_scratch_bytes(const QgemmPlan& plan);

// X: [tokens, ldx] uint8; ep.c [tokens, ldc]; ep.scale / ep.bias per feature;
// a residual is [tokens, ld_residual]. Never allocates.
void qlinear_run(const QgemmPlan& plan, const QlinearWeightsView& w, const uint8_t* x, int64_t ldx,
                 const QgemmEpilogue& ep, void* scratch, ThreadPool* pool);

}  // namespace synet
