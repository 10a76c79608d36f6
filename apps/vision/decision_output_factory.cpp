#include "decision_output_factory.h"

#include <cstdio>

#include "can_decision_output.h"

namespace synet::app {

namespace {

class StdoutOutput final : public DecisionOutput {
 public:
  Status publish(const Decision& d) override {
    int blocked = 0;
    if (d.grid != nullptr)
      for (size_t i = 0; i < d.grid->value.size(); ++i) blocked += d.grid->valid[i] && d.grid->value[i] < 6;
    std::printf("frame %llu %s reason=%s faults=0x%02x nearest_m=%.2f latency_ms=%.2f misses=%u blocked_cells=%d\n",
                static_cast<unsigned long long>(d.frame), d.stop ? "STOP" : "GO", bridge::stop_reason_name(d.reason),
                d.fault_bits, d.nearest_m, d.latency_ms, d.deadline_misses, blocked);
    std::fflush(stdout);
    return {};
  }
};

}  // namespace

Expected<std::unique_ptr<DecisionOutput>> open_decision_output(const std::string& spec, const RunConfig& cfg) {
  if (spec == "stdout") return std::unique_ptr<DecisionOutput>(std::make_unique<StdoutOutput>());
  return open_can_output(spec, cfg);
}

}  // namespace synet::app
