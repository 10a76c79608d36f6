// The input data `synet bench` feeds: .npy files named on the command line,
// else deterministic pseudo-random values, so every run, and every framework
// in --compare, sees the same bytes.
#pragma once

#include <string>
#include <vector>

#include "synet/synet.h"

namespace synet::cli {

// `specs` are "NAME=FILE.npy" (or "FILE.npy" for a one-input model). Inputs
// without a file get values in [0, 1) (float32; fixed seed) or zeros (other
// dtypes, which are usually indices). False and *error on a bad spec or a
// file whose dtype/shape does not match.
bool fill_inputs(Session& session, const Model& model, const std::vector<std::string>& specs, std::string* error);

struct SavedInput {
  std::string name;
  std::string path;
};
// Writes each graph input's current contents as DIR/input<i>.npy, for a
// framework in another process.
bool save_inputs(const Session& session, const Model& model, const std::string& dir, std::vector<SavedInput>* out,
                 std::string* error);

}  // namespace synet::cli
