// DecisionOutput over the CAN bridge (firmware_bridge): every frame a STOP
// (or GO) command, the grid, and the heartbeat state, which the bridge's
// own heartbeat thread keeps sending at a fixed rate even if this loop
// stalls. SocketCAN interfaces and candump logs ("log:FILE") alike.
#pragma once

#include <memory>
#include <string>

#include "decision_output.h"
#include "run_config.h"

namespace synet::app {

Expected<std::unique_ptr<DecisionOutput>> open_can_output(const std::string& spec, const RunConfig& cfg);

}  // namespace synet::app
