// One ONNX backend node test (DIR/node/test_x/): import, run every data set,
// compare. Runs in-process; the driver forks around it to survive crashes.
#pragma once

#include <string>

namespace synet {

enum class CaseResult { kPass, kFail, kUnsupported, kCrash, kTimeout };
const char* case_result_name(CaseResult r);

struct CaseOutcome {
  CaseResult result = CaseResult::kFail;
  std::string message;  // why it failed / what is unsupported; empty on pass
};

struct CaseOptions {
  int num_threads = 2;
  // ONNX's backend tests use rtol 1e-3, atol 1e-7; atol is looser here because
  // our kernels reorder float sums.
  double rtol = 1e-3;
  double atol = 1e-5;
};

CaseOutcome run_node_case(const std::string& case_dir, const CaseOptions& options);

// The op type of the test's node ("" if the model cannot be read). Multi-node
// graphs (the *_expanded function bodies) report their first node's op type;
// the driver groups them with their non-expanded sibling instead when it exists.
std::string node_case_op_type(const std::string& case_dir, int* node_count);

}  // namespace synet
