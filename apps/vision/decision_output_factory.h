// Opens the output `synet run --can` names.
#pragma once

#include <memory>
#include <string>

#include "decision_output.h"
#include "run_config.h"

namespace synet::app {

// "stdout": one line per frame (for trying the pipeline out);
// "log:FILE" and an interface name: the CAN bridge.
Expected<std::unique_ptr<DecisionOutput>> open_decision_output(const std::string& spec, const RunConfig& cfg);

}  // namespace synet::app
