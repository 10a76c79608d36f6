// Human-readable names for the protocol's fields, shared by the tools that
// print decoded traffic (synet-controller-sim, `synet replay`).
#pragma once

#include <cstdint>
#include <string>

namespace synet::can {

// SBP_STOP_* bits: "obstacle,holding"; "-" for none.
std::string stop_reasons_text(uint8_t reasons);
// SBP_STATE_*: "OK", "STALLED", ...; "?" for values outside the protocol.
const char* state_text(uint8_t state);
// SBD_WHY_* bits of a decoder decision: "heartbeat-timeout,command-stop".
std::string why_text(uint16_t why);
// SBP_FAULT_* bits of a heartbeat: "deadline,camera"; "-" for none.
std::string faults_text(uint8_t faults);

}  // namespace synet::can
