// The INT8 micro-kernels this CPU can run, once each: every kernel set, with
// and without its dot-product sub-feature (VNNI / AVX-VNNI / dotprod), so the
// fallbacks inside a set are tested too. Shared by the q* kernel tests.
#pragma once

#include <string>
#include <vector>

#include "common/qgemm.h"
#include "kernel_test_util.h"

namespace synet::test {

struct QVariant {
  IsaLevel isa;
  bool allow_dot;
  std::string name;
};

inline std::vector<QVariant> qkernel_variants() {
  std::vector<QVariant> out;
  for (IsaLevel isa : runnable_isas(true))
    for (bool dot : {true, false}) {
      const std::string name = qgemm_ukernel(isa, &cpu_features(), dot).name;
      bool seen = false;
      for (const QVariant& v : out) seen = seen || v.name == name;
      if (!seen) out.push_back({isa, dot, name});
    }
  return out;
}

}  // namespace synet::test
