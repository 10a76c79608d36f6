// The importer's graph passes, run in this order by import_onnx_*(). Each
// keeps the graph valid (check_graph() holds after it).
#pragma once

#include <optional>
#include <vector>

#include "graph.h"
#include "synet/status.h"

namespace synet {

// Topologically sorts, infers every output's dtype/shape with the op's
// infer(), and folds nodes whose inputs are all constant (and every Shape
// node). Folded nodes are removed.
Status resolve_shapes_and_fold(Graph& g);

// Identity (and inference-mode Dropout, imported as Identity) removed, and
// Pad with constant all-zero pads, which is one.
Status remove_identity(Graph& g);
// BatchNormalization after a Conv folded into the Conv's weight and bias.
Status fold_batchnorm(Graph& g);
// Decomposed LayerNorm chain -> LayerNormalization.
Status fuse_layernorm(Graph& g);
// Erf-form GELU chain -> Gelu.
Status fuse_gelu(Graph& g);
// x * HardSigmoid(x, 1/6, 0.5) -> HardSwish (pre-opset-14 exports).
Status fuse_hardswish(Graph& g);
// MatMul(Q, Kt) [scaled] -> Softmax(-1) -> MatMul(., V) -> Attention.
Status fuse_attention(Graph& g);
// Transpose(heads <-> tokens) around an Attention's operands and output
// dropped: Attention(token_major = 1) reads the Linear layers' layout.
Status attention_token_major(Graph& g);
// MatMul(X, constant W [K, N]) + Add(constant bias of N values) -> MatMul(X, W, bias).
Status fuse_matmul_bias(Graph& g);
// MatMul(X, constant W) read only by Slices that cut its columns into
// windows -> MatMul with `split` outputs (the QKV projection's Q, K, V).
Status split_linear_outputs(Graph& g);
// MatMul | Gemm (constant weights) [+ Reshapes] + Add residual -> MatMul |
// Gemm with the residual as input 3 [+ the Reshapes].
Status fuse_linear_residual(Graph& g);
// Conv [+ Add residual] [+ Relu | Clip | HardSwish] -> one Conv.
Status fuse_conv_activation(Graph& g);
// Conv(Concat(X, Resize(small P)...)) -> Conv(X) + a ResizeConv chain (PSP heads).
Status fuse_resize_conv(Graph& g);
// Nodes that reach no output, unused tensors and storage dropped; tensors renumbered.
Status eliminate_dead_code(Graph& g);

// Validates indices, single production, topological order, inputs/constants,
// and that re-running infer() reproduces every stored dtype and shape.
Status check_graph(const Graph& g);

}  // namespace synet
