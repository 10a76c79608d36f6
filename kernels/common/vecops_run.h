// Threaded drivers over a VecOps table (vecops.h): the same contracts as the
// reference kernels they replace (ref/layernorm_ref.h, softmax_ref.h, ...),
// plus the kernel set to use.
//
// Work is cut into at most one chunk per pool thread, and no chunk smaller
// than a few thousand elements (waking a worker costs about as much as
// that), so small tensors run inline. Chunks hold whole rows (or, for
// pointwise ops, 64-element aligned blocks) and every element is computed
// the same way in any chunk: results are bit-identical for any thread count.
// Nothing here allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/vecops.h"
#include "ref/broadcast_ref.h"
#include "ref/resize_ref.h"
#include "ref/softmax_ref.h"

namespace synet {

class ThreadPool;

void layernorm_f32_vec(const VecOps& k, const LayerNormParams& p, const float* x, const float* scale,
                       const float* bias, float* y, ThreadPool* pool);
// Needs p.inner == 1 (softmax over the last axis); callers keep the reference otherwise.
void softmax_f32_vec(const VecOps& k, const SoftmaxParams& p, const float* x, float* y, ThreadPool* pool);
void gelu_f32_vec(const VecOps& k, const float* x, float* y, int64_t n, ThreadPool* pool);
// op must satisfy unary_vectorised(op). `y` may equal `x`.
void unary_f32_vec(const VecOps& k, ref::UnaryOp op, const ref::UnaryParams& p, const float* x, float* y,
                   int64_t n, ThreadPool* pool);
void clip_f32_vec(const VecOps& k, const float* x, float* y, int64_t n, float lo, float hi, ThreadPool* pool);
// Per-tensor QuantizeLinear / DequantizeLinear (ref/quantize_ref.h).
void quantize_u8_vec(const VecOps& k, const float* x, uint8_t* q, int64_t n, float scale, int32_t zero_point,
                     ThreadPool* pool);
void quantize_s8_vec(const VecOps& k, const float* x, int8_t* q, int64_t n, float scale, int32_t zero_point,
                     ThreadPool* pool);
void dequantize_u8_vec(const VecOps& k, const uint8_t* q, float* x, int64_t n, float scale, int32_t zero_point,
                       ThreadPool* pool);
void dequantize_s8_vec(const VecOps& k, const int8_t* q, float* x, int64_t n, float scale, int32_t zero_point,
                       ThreadPool* pool);
// op must satisfy binary_vectorised(op); float32 operands laid out by `plan`
// (ref/broadcast_ref.h). `y` may alias `a` when a has the output's shape.
void binary_f32_vec(const VecOps& k, ref::BinaryOp op, const ref::BroadcastPlan& plan, const float* a,
                    const float* b, float* y, ThreadPool* pool);
void global_avgpool_f32_vec(const VecOps& k, const float* x, float* y, int64_t outer, int64_t inner,
                            ThreadPool* pool);
void maxpool2d_f32_vec(const VecOps& k, const PoolParams& p, const float* x, float* y, ThreadPool* pool);
void avgpool2d_f32_vec(const VecOps& k, const PoolParams& p, const float* x, float* y, ThreadPool* pool);

// Resize column tables as int32 (gather indices), made once in create().
struct ResizeColumns {
  std::vector<int32_t> c0, c1;
  std::vector<float> lx;
};
// False when the input row is too wide for int32 indices (callers then keep
// the reference kernel).
bool make_resize_columns(const ResizeAxisTable& cols, int64_t in_w, ResizeColumns* out);
// Linear mode caches the horizontally interpolated source rows, two per
// thread slot: `slots` slots of resize_slot_floats(p) floats each.
size_t resize_slot_floats(const ResizeParams& p);
// p.rows is the reference's row table; `cols` replaces p.cols. `scratch`
// holds slots * resize_slot_floats(p) floats (64-byte aligned); slots >= 1.
void resize2d_f32_vec(const VecOps& k, const ResizeParams& p, const ResizeColumns& cols, const float* x, float* y,
                      float* scratch, int slots, ThreadPool* pool);

}  // namespace synet
