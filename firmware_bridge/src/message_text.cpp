#include "synet_bridge/message_text.h"

#include "sbd_decoder.h"

namespace synet::can {

namespace {

std::string bit_names(unsigned bits, const char* const* names, unsigned count) {
  std::string s;
  for (unsigned b = 0; b < count; ++b) {
    if (!(bits & (1u << b))) continue;
    if (!s.empty()) s += ',';
    s += names[b];
  }
  return s.empty() ? "-" : s;
}

}  // namespace

std::string stop_reasons_text(uint8_t reasons) {
  static const char* const kNames[] = {"obstacle", "no-view", "holding", "safety", "startup", "shutdown", "operator"};
  return bit_names(reasons, kNames, 7);
}

const char* state_text(uint8_t state) {
  static const char* const kNames[] = {"BOOT", "OK", "STALLED", "FAULT", "SHUTDOWN"};
  return state <= SBP_STATE_MAX ? kNames[state] : "?";
}

std::string why_text(uint16_t why) {
  std::string s;
  for (unsigned b = 0; b < SBD_WHY_COUNT; ++b) {
    const auto bit = static_cast<uint16_t>(1u << b);
    if (!(why & bit)) continue;
    if (!s.empty()) s += ',';
    s += sbd_why_name(bit);
  }
  return s;
}

std::string faults_text(uint8_t faults) {
  static const char* const kNames[] = {"deadline", "camera", "bad-output", "internal", "no-view", "can", "recovering", "stalled"};
  return bit_names(faults, kNames, 8);
}

}  // namespace synet::can
