// The compute-op table: conv, pooling, resize, matmul/gemm, normalization,
// reductions, softmax, gelu. Each family's code is under ops/compute/.
#include "ops/compute/compute_defs.h"
#include "ops/op_def.h"

namespace synet {

namespace {
using namespace compute;
constexpr OpDef kComputeOps[] = {
    {OpType::kConv, conv_infer, conv_create, conv_macs, false, false},
    {OpType::kMaxPool, maxpool_infer, maxpool_create, maxpool_macs, false, false},
    {OpType::kAveragePool, avgpool_infer, avgpool_create, avgpool_macs, false, false},
    {OpType::kGlobalAveragePool, global_avgpool_infer, global_avgpool_create, global_avgpool_macs, false, false},
    {OpType::kBatchNormalization, batchnorm_infer, batchnorm_create, batchnorm_macs, false, false},
    {OpType::kMatMul, matmul_infer, matmul_create, matmul_macs, false, false},
    {OpType::kGemm, gemm_infer, gemm_create, gemm_macs, false, false},
    {OpType::kSoftmax, softmax_infer, softmax_create, softmax_macs, false, false},
    {OpType::kLayerNormalization, layernorm_infer, layernorm_create, layernorm_macs, false, false},
    {OpType::kReduceMean, reduce_infer, reduce_create, reduce_macs, false, false},
    {OpType::kReduceSum, reduce_infer, reduce_create, reduce_macs, false, false},
    {OpType::kReduceL2, reduce_infer, reduce_create, reduce_macs, false, false},
    {OpType::kReduceMax, reduce_infer, reduce_create, reduce_macs, false, false},
    {OpType::kResize, resize_infer, resize_create, resize_macs, false, false},
    {OpType::kGelu, gelu_infer, gelu_create, gelu_macs, false, false},
    {OpType::kAttention, attention_infer, attention_create, attention_macs, false, false},
    {OpType::kQConv, qconv_infer, qconv_create, qconv_macs, false, false},
    {OpType::kQLinear, qlinear_infer, qlinear_create, qlinear_macs, false, false},
    {OpType::kResizeConv, resize_conv_infer, resize_conv_create, resize_conv_macs, false, false},
};
}  // namespace

std::span<const OpDef> compute_op_defs() { return kComputeOps; }

}  // namespace synet
