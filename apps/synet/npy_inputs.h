// Fills a session's inputs from .npy files named on the command line
// (`--input NAME=FILE.npy`, or `--input FILE.npy` for a one-input model),
// checking each file's dtype and shape against the input. Shared by
// `synet infer` and `synet bench`.
#pragma once

#include <string>
#include <vector>

#include "synet/synet.h"

namespace synet::cli {

// On success (*fed)[i] tells whether model.inputs()[i] got a file. False and
// *error on a bad spec, an unreadable file or a dtype/shape mismatch.
bool load_npy_inputs(Session& session, const Model& model, const std::vector<std::string>& specs,
                     std::vector<bool>* fed, std::string* error);

}  // namespace synet::cli
