// Placeholder table; the tensor-op group fills it.
#include "ops/op_def.h"
namespace synet {
std::span<const OpDef> tensor_op_defs() { return {}; }
}  // namespace synet
