#include "can_decision_output.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "safety_monitor.h"
#include "synet_bridge/bridge_tx.h"
#include "synet_bridge/heartbeat_sender.h"
#include "synet_bridge/transport.h"

namespace synet::app {

namespace {

uint8_t stop_reasons(const Decision& d) {
  uint8_t r = 0;
  switch (d.reason) {
    case bridge::StopReason::kObstacle: r |= SBP_STOP_OBSTACLE; break;
    case bridge::StopReason::kNoView: r |= SBP_STOP_NO_VIEW; break;
    case bridge::StopReason::kHolding: r |= SBP_STOP_HOLDING; break;
    case bridge::StopReason::kClear: break;
  }
  // Faults other than "recovering" mean the safety monitor forced it.
  if (d.fault_bits & ~bridge::kFaultRecovering) r |= SBP_STOP_SAFETY;
  if (d.fault_bits & bridge::kFaultRecovering) r |= SBP_STOP_HOLDING;
  return r;
}

class CanOutput final : public DecisionOutput {
 public:
  CanOutput(std::unique_ptr<can::BridgeTx> tx, const RunConfig& cfg)
      : tx_(std::move(tx)), model_id_(cfg.model_id), ground_(cfg.has_camera) {
    can::HeartbeatOptions ho;
    ho.period = std::chrono::milliseconds(std::max<int64_t>(1, static_cast<int64_t>(1000.0 / cfg.heartbeat_hz)));
    // No fresh state within a few frame budgets: the beat says "stalled".
    ho.stall_budget = std::chrono::milliseconds(static_cast<int64_t>(cfg.safety.frame_budget_ms * 3));
    hb_ = std::make_unique<can::HeartbeatSender>(*tx_, ho);
  }
  Status start() {
    can::HeartbeatState h;
    h.state = can::RuntimeState::kBoot;
    h.model_id = static_cast<uint8_t>(model_id_);
    hb_->update(h);
    return hb_->start();
  }

  Status publish(const Decision& d) override {
    can::StopState s;
    s.stop = d.stop;
    s.reasons = d.stop ? stop_reasons(d) : 0;
    s.source_frame = static_cast<uint16_t>(d.frame);
    s.obstacle_m = d.nearest_m;
    tx_->send_stop(s);  // first: it has the highest priority and is never dropped
    Status st;
    if (d.grid != nullptr) {
      cells_.resize(d.grid->value.size());
      for (size_t i = 0; i < cells_.size(); ++i) cells_[i] = can::wire_cell(d.grid->value[i], d.grid->valid[i] != 0);
      can::GridMessage g;
      g.rows = static_cast<uint8_t>(d.grid->rows);
      g.cols = static_cast<uint8_t>(d.grid->cols);
      g.kind = ground_ ? can::GridKind::kGround : can::GridKind::kImage;
      g.source_frame = static_cast<uint16_t>(d.frame);
      g.cells = cells_;
      st = tx_->send_grid(g);
    }
    can::HeartbeatState h;
    h.state = d.fault_bits != 0 ? can::RuntimeState::kFault : can::RuntimeState::kOk;
    h.faults = static_cast<uint8_t>(d.fault_bits & 0x7F);
    h.frames = static_cast<uint32_t>(d.frame);
    h.latency_ms = static_cast<float>(d.latency_ms);
    h.deadline_misses = d.deadline_misses;
    h.model_id = static_cast<uint8_t>(model_id_);
    hb_->update(h);
    return st;
  }

  // Bus-off / error-passive / lost frames: the safety monitor stops the robot.
  uint16_t output_faults() const override { return tx_->can_faults() != 0 ? bridge::kFaultCanBus : 0; }

  void close() override {
    can::StopState s;  // leave the robot stopped
    s.stop = true;
    s.reasons = SBP_STOP_SHUTDOWN;
    tx_->send_stop(s);
    hb_->stop();
    tx_->flush(std::chrono::milliseconds(200));
  }

 private:
  std::unique_ptr<can::BridgeTx> tx_;
  std::unique_ptr<can::HeartbeatSender> hb_;
  int model_id_;
  bool ground_;
  std::vector<uint8_t> cells_;
};

}  // namespace

Expected<std::unique_ptr<DecisionOutput>> open_can_output(const std::string& spec, const RunConfig& cfg) {
  SYNET_ASSIGN_OR_RETURN(std::unique_ptr<can::Transport> t, can::open_transport(spec));
  SYNET_ASSIGN_OR_RETURN(std::unique_ptr<can::BridgeTx> tx, can::BridgeTx::create(std::move(t)));
  auto out = std::make_unique<CanOutput>(std::move(tx), cfg);
  SYNET_RETURN_IF_ERROR(out->start());
  return std::unique_ptr<DecisionOutput>(std::move(out));
}

}  // namespace synet::app
