#include "ops/op_def.h"
#include "str_cat.h"

namespace synet {

std::string NodeView::where() const {
  return cat("node '", node.name, "' (", op_type_name(node.op), "): ");
}

const OpDef* find_op_def(OpType op) {
  for (auto table : {compute_op_defs(), tensor_op_defs()}) {
    for (const OpDef& def : table)
      if (def.type == op) return &def;
  }
  return nullptr;
}

}  // namespace synet
