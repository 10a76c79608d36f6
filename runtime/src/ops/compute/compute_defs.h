// Entry points of each compute-op family; compute_ops.cpp lists them in the
// OpDef table. Each family lives in its own file under ops/compute/.
#pragma once

#include <cstdint>
#include <memory>

#include "ops/op_def.h"

namespace synet::compute {

#define SYNET_COMPUTE_OP(prefix)                                                                 \
  Status prefix##_infer(const NodeView& v);                                                     \
  Expected<std::unique_ptr<Kernel>> prefix##_create(const NodeView& v, const KernelConfig& cfg); \
  uint64_t prefix##_macs(const NodeView& v);

SYNET_COMPUTE_OP(conv)
SYNET_COMPUTE_OP(batchnorm)
SYNET_COMPUTE_OP(maxpool)
SYNET_COMPUTE_OP(avgpool)
SYNET_COMPUTE_OP(global_avgpool)
SYNET_COMPUTE_OP(resize)
SYNET_COMPUTE_OP(matmul)
SYNET_COMPUTE_OP(gemm)
SYNET_COMPUTE_OP(softmax)
SYNET_COMPUTE_OP(layernorm)
SYNET_COMPUTE_OP(reduce)  // ReduceMean, ReduceSum, ReduceL2, ReduceMax (dispatch on node.op)
SYNET_COMPUTE_OP(gelu)
SYNET_COMPUTE_OP(attention)  // fused Q·Kᵀ -> softmax -> ·V (SyNeT-specific)
SYNET_COMPUTE_OP(qconv)      // INT8 convolution, requantisation fused (SyNeT-specific)
SYNET_COMPUTE_OP(resize_conv)  // Conv of a Resize, factorised (SyNeT-specific)
SYNET_COMPUTE_OP(qlinear)    // INT8 linear layer (MatMul / Gemm), requantisation fused (SyNeT-specific)

#undef SYNET_COMPUTE_OP

}  // namespace synet::compute
