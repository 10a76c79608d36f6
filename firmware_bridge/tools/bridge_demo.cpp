// synet-bridge-demo: a scripted producer on the real bridge stack (BridgeTx,
// HeartbeatSender, SocketCAN or log transport), for the integration tests
// and as the wiring example for `synet run`. Frame k carries a grid whose
// cell (r, c) is (7r + 3c + k) mod 16 (so 15, "invalid", occurs too), a
// command (GO, or STOP inside --stop-from/--stop-until) and a heartbeat
// state update; --stall-from and --fault-from script the failures.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "synet_bridge/bridge_tx.h"
#include "synet_bridge/heartbeat_sender.h"

namespace {

using namespace synet::can;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

const char kUsage[] =
    "usage: synet-bridge-demo --can IFACE|log:FILE [options]\n"
    "  --rate HZ            grids and commands per second (10)\n"
    "  --frames N           frames to send, 0 = until SIGTERM/SIGINT (0)\n"
    "  --grid RxC           grid size (16x16)\n"
    "  --layout auto|classic|fd   grid layout (auto: FD when the interface allows)\n"
    "  --stop-from K        command STOP (obstacle) from frame K on\n"
    "  --stop-until K       ... until frame K (exclusive)\n"
    "  --stall-from K       the producer stops at frame K (heartbeat goes on: STALLED)\n"
    "  --fault-from K       heartbeat state FAULT from frame K on\n"
    "  --heartbeat-ms N     heartbeat period (50)\n"
    "  --stall-budget-ms N  producer staleness that makes the heartbeat STALLED (300)\n"
    "  --model-id N         (7)\n"
    "  --print-frames       print one line per frame (realtime timestamp)\n"
    "  --log-fd             with log:FILE, log a CAN FD bus (FD grids)\n"
    "On exit: a STOP (shutdown) command and a SHUTDOWN heartbeat, then stats on stderr.\n";

struct Options {
  std::string can;
  double rate = 10;
  long frames = 0;
  int rows = 16, cols = 16;
  std::string layout = "auto";
  long stop_from = -1, stop_until = -1, stall_from = -1, fault_from = -1;
  int heartbeat_ms = 50, stall_budget_ms = 300, model_id = 7;
  bool print_frames = false;
  bool log_fd = false;
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    auto num = [&](auto& out) {
      if (!v) return false;
      ++i;
      out = static_cast<std::remove_reference_t<decltype(out)>>(std::strtod(v, nullptr));
      return true;
    };
    bool ok = true;
    if (a == "--can" && v) {
      o.can = v;
      ++i;
    } else if (a == "--rate") ok = num(o.rate);
    else if (a == "--frames") ok = num(o.frames);
    else if (a == "--grid" && v) {
      ++i;
      ok = std::sscanf(v, "%dx%d", &o.rows, &o.cols) == 2 && o.rows > 0 && o.cols > 0 && o.rows < 256 && o.cols < 256;
    } else if (a == "--layout" && v) {
      o.layout = v;
      ++i;
      ok = o.layout == "auto" || o.layout == "classic" || o.layout == "fd";
    } else if (a == "--stop-from") ok = num(o.stop_from);
    else if (a == "--stop-until") ok = num(o.stop_until);
    else if (a == "--stall-from") ok = num(o.stall_from);
    else if (a == "--fault-from") ok = num(o.fault_from);
    else if (a == "--heartbeat-ms") ok = num(o.heartbeat_ms);
    else if (a == "--stall-budget-ms") ok = num(o.stall_budget_ms);
    else if (a == "--model-id") ok = num(o.model_id);
    else if (a == "--print-frames") o.print_frames = true;
    else if (a == "--log-fd") o.log_fd = true;
    else ok = false;
    if (!ok) {
      std::fprintf(stderr, "synet-bridge-demo: bad argument '%s'\n", a.c_str());
      return false;
    }
  }
  return !o.can.empty() && o.rate > 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  Options o;
  if (argc > 1 && (!std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help"))) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (!parse(argc, argv, o)) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  TransportOptions topt;
  topt.log_fd = o.log_fd;
  topt.on_event = [](const std::string& e) { std::fprintf(stderr, "synet-bridge-demo: %s\n", e.c_str()); };
  auto transport = open_transport(o.can, topt);
  if (!transport.ok()) {
    std::fprintf(stderr, "synet-bridge-demo: %s\n", transport.status().to_string().c_str());
    return 1;
  }
  BridgeOptions bopt;
  if (o.layout == "classic") bopt.grid_layout = GridLayout::kClassic;
  if (o.layout == "fd") bopt.grid_layout = GridLayout::kFd;
  auto tx = BridgeTx::create(std::move(*transport), bopt);
  if (!tx.ok()) {
    std::fprintf(stderr, "synet-bridge-demo: %s\n", tx.status().to_string().c_str());
    return 1;
  }
  BridgeTx& bridge = **tx;
  HeartbeatSender hb(bridge, {std::chrono::milliseconds(o.heartbeat_ms), std::chrono::milliseconds(o.stall_budget_ms), true});
  HeartbeatState state;
  state.model_id = static_cast<uint8_t>(o.model_id);
  hb.update(state);
  if (synet::Status st = hb.start(); !st.ok()) {
    std::fprintf(stderr, "synet-bridge-demo: %s\n", st.to_string().c_str());
    return 1;
  }
  std::printf("sending on %s, grid %dx%d %s, %.1f Hz\n", bridge.describe().c_str(), o.rows, o.cols,
              bridge.grid_layout() == GridLayout::kFd ? "fd" : "classic", o.rate);

  std::vector<uint8_t> cells(static_cast<size_t>(o.rows) * o.cols);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / o.rate));
  auto next = std::chrono::steady_clock::now();
  for (long k = 0; !g_stop && (o.frames == 0 || k < o.frames); ++k) {
    if (o.stall_from >= 0 && k >= o.stall_from) {  // the producer hangs; only the heartbeat thread runs
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      --k;
      continue;
    }
    const int64_t frame_time = realtime_us();  // "capture": the moment frame k exists
    for (int r = 0; r < o.rows; ++r)
      for (int c = 0; c < o.cols; ++c) cells[static_cast<size_t>(r * o.cols + c)] = static_cast<uint8_t>((7 * r + 3 * c + k) % 16);
    const auto frame = static_cast<uint16_t>(k & 0xFFFF);
    const bool stop = o.stop_from >= 0 && k >= o.stop_from && (o.stop_until < 0 || k < o.stop_until);
    StopState s;
    s.stop = stop;
    s.reasons = stop ? SBP_STOP_OBSTACLE : 0;
    s.source_frame = frame;
    s.obstacle_m = stop ? 1.2f : -1.f;
    // The decision first: it is the message the controller must not miss.
    bridge.send_stop(s);
    if (synet::Status st = bridge.send_grid({static_cast<uint8_t>(o.rows), static_cast<uint8_t>(o.cols), GridKind::kImage, frame, cells});
        !st.ok()) {
      std::fprintf(stderr, "synet-bridge-demo: %s\n", st.to_string().c_str());
      return 1;
    }
    state.state = o.fault_from >= 0 && k >= o.fault_from ? RuntimeState::kFault : RuntimeState::kOk;
    state.faults = state.state == RuntimeState::kFault ? SBP_FAULT_INTERNAL : 0;
    state.frames = static_cast<uint32_t>(k + 1);
    state.latency_ms = 12.f;
    hb.update(state);
    if (o.print_frames)
      std::printf("frame %ld realtime=%.6f command=%s\n", k, frame_time / 1e6, stop ? "STOP" : "GO");
    next += period;
    std::this_thread::sleep_until(next);
  }

  StopState bye;
  bye.reasons = SBP_STOP_SHUTDOWN;
  bridge.send_stop(bye);
  hb.stop();  // sends the SHUTDOWN heartbeat
  bridge.flush(std::chrono::milliseconds(500));
  const BridgeStats st = bridge.stats();
  std::fprintf(stderr,
               "synet-bridge-demo: grids=%llu sent=%llu heartbeats=%llu superseded(cmd=%llu hb=%llu grid=%llu) "
               "stale=%llu link_down_drops=%llu retries=%llu enobufs=%llu eagain=%llu reopens=%llu error_frames=%llu "
               "can_faults=0x%02X\n",
               (unsigned long long)st.grids, (unsigned long long)st.tx.sent, (unsigned long long)hb.beats(),
               (unsigned long long)st.tx.commands_superseded, (unsigned long long)st.tx.heartbeats_superseded,
               (unsigned long long)st.tx.grid_frames_superseded, (unsigned long long)st.tx.grid_frames_stale,
               (unsigned long long)st.tx.grid_frames_link_down, (unsigned long long)st.tx.retries,
               (unsigned long long)st.transport.no_buffers, (unsigned long long)st.transport.would_block,
               (unsigned long long)st.transport.reopens, (unsigned long long)st.transport.error_frames, st.can_faults);
  return 0;
}
