// Placeholder table; the compute-op group fills it.
#include "ops/op_def.h"
namespace synet {
std::span<const OpDef> compute_op_defs() { return {}; }
}  // namespace synet
