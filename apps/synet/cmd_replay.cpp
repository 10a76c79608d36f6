// `synet replay LOG`: reads a candump log back (what `synet run --can log:FILE`
// or `candump -L` wrote) and prints its traffic as the protocol defines it,
// checked by the controller's own C99 decoder: commands, heartbeat changes,
// completed grids, and every frame the decoder rejects. With --can IFACE the
// frames are also put back on a bus with the log's timing, like canplayer,
// so a controller (or synet-controller-sim) can be exercised with a recorded run.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "cli.h"
#include "commands.h"
#include "sbd_decoder.h"
#include "synet_bridge/candump_log.h"
#include "synet_bridge/message_text.h"
#include "synet_bridge/transport.h"

namespace synet::cli {

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

// What the log's frames mean, one line per event worth reading.
class TrafficPrinter {
 public:
  TrafficPrinter(bool show_grids, bool quiet) : show_grids_(show_grids), quiet_(quiet) {
    sbd_config cfg;
    sbd_config_default(&cfg);
    cfg.command_timeout = 0;  // replay prints content; supervision is the controller sim's job
    sbd_init(&dec_, &cfg);
  }

  void on_frame(const can::LoggedFrame& lf, double t_ms) {
    const can::CanFrame& f = lf.frame;
    if (f.id & can::kCanErrFlag) {
      ++error_frames_;
      line(t_ms, "CAN error frame class=0x%08" PRIX32, f.id & can::kCanEffMask);
      return;
    }
    const sbd_result r = sbd_on_frame(&dec_, f.id, f.data.data(), f.len, static_cast<uint32_t>(t_ms * 1000.0));
    if (SBD_IS_REJECT(r)) {
      line(t_ms, "REJECT id=0x%03" PRIX32 " len=%u: %s", f.id & can::kCanEffMask, f.len, sbd_result_name(r));
      return;
    }
    if (r == SBD_GRID_COMPLETE) print_grid(t_ms);
    if (r != SBD_ACCEPTED) return;
    if (f.id == SBP_ID_COMMAND) print_command(t_ms);
    if (f.id == SBP_ID_HEARTBEAT) print_heartbeat(t_ms);
  }

  void summary(double span_ms) const {
    const sbd_stats* s = sbd_get_stats(&dec_);
    std::string rej;
    for (int r = SBD_REJECT_UNKNOWN_ID; r < SBD_RESULT_COUNT; ++r) {
      if (!s->results[r]) continue;
      if (!rej.empty()) rej += ' ';
      rej += sbd_result_name(static_cast<sbd_result>(r));
      rej += '=';
      rej += std::to_string(s->results[r]);
    }
    std::printf("replay: %u frames over %.3f s: %u commands (%u STOP after GO), %u heartbeats, %u grids (%u dropped), "
                "%u error frames, rejected {%s}\n",
                s->frames + error_frames_, span_ms / 1000.0, s->commands, stop_transitions_, s->heartbeats,
                s->grids_completed, s->grids_dropped, error_frames_, rej.c_str());
  }

 private:
  template <class... A>
  void line(double t_ms, const char* fmt, A... a) const {
    if (quiet_) return;
    std::printf("[%10.3f ms] ", t_ms);
    std::printf(fmt, a...);
    std::printf("\n");
  }

  void print_command(double t_ms) {
    const sbd_command* c = sbd_last_command(&dec_);
    const bool stop = c->command != SBP_COMMAND_GO;
    // Commands repeat every frame; print the changes.
    if (have_cmd_ && stop == last_stop_ && c->reasons == last_reasons_) return;
    if (have_cmd_ && stop && !last_stop_) ++stop_transitions_;
    have_cmd_ = true;
    last_stop_ = stop;
    last_reasons_ = c->reasons;
    char obstacle[32] = "none";
    if (c->obstacle_dm != SBP_OBSTACLE_NONE) std::snprintf(obstacle, sizeof obstacle, "%.1fm", c->obstacle_dm / 10.0);
    line(t_ms, "COMMAND %s reasons=%s source_frame=%u obstacle=%s", stop ? "STOP" : "GO",
         can::stop_reasons_text(c->reasons).c_str(), c->source_frame, obstacle);
  }

  void print_heartbeat(double t_ms) {
    const sbd_heartbeat* h = sbd_last_heartbeat(&dec_);
    const unsigned key = h->state | (unsigned{h->can_faults} << 4) | (unsigned{h->faults} << 8) |
                         (unsigned{h->model_id} << 16);
    if (have_hb_ && key == hb_key_) return;
    have_hb_ = true;
    hb_key_ = key;
    line(t_ms, "HEARTBEAT state=%s faults=%s can_faults=0x%02X frame=%u latency=%ums misses=%u model=%u",
         can::state_text(h->state), can::faults_text(h->faults).c_str(), h->can_faults, h->frame, h->latency_ms,
         h->deadline_misses, h->model_id);
  }

  void print_grid(double t_ms) {
    const sbd_grid* g = sbd_last_grid(&dec_);
    unsigned blocked = 0, invalid = 0;
    for (unsigned r = 0; r < g->rows; ++r)
      for (unsigned c = 0; c < g->cols; ++c) {
        const uint8_t v = sbd_grid_cell(g, r, c);
        invalid += v == SBP_CELL_INVALID;
        blocked += v < 7;
      }
    line(t_ms, "GRID seq=%u %ux%u %s %s source_frame=%u blocked=%u invalid=%u", g->seq, g->rows, g->cols,
         g->kind == SBP_GRID_KIND_GROUND ? "ground" : "image", g->layout == SBP_GRID_LAYOUT_FD ? "fd" : "classic",
         g->source_frame, blocked, invalid);
    if (!show_grids_ || quiet_) return;
    // '#' blocked, '+' uncertain, '.' free, ' ' unseen; row 0 is the far end.
    std::string row;
    for (unsigned r = 0; r < g->rows; ++r) {
      row.assign("    ");
      for (unsigned c = 0; c < g->cols; ++c) {
        const uint8_t v = sbd_grid_cell(g, r, c);
        row += v == SBP_CELL_INVALID ? ' ' : v < 5 ? '#' : v < 10 ? '+' : '.';
      }
      std::printf("%s\n", row.c_str());
    }
  }

  bool show_grids_, quiet_;
  sbd_decoder dec_;
  bool have_cmd_ = false, last_stop_ = false, have_hb_ = false;
  uint8_t last_reasons_ = 0;
  unsigned hb_key_ = 0;
  unsigned stop_transitions_ = 0, error_frames_ = 0;
};

// Puts one frame on the bus, waiting (bounded) while the queue is full.
bool send_frame(can::Transport& t, const can::CanFrame& f) {
  for (int attempt = 0; attempt < 1000 && !g_stop.load(); ++attempt) {
    switch (t.write(f)) {
      case can::WriteResult::kOk: return true;
      case can::WriteResult::kWouldBlock: t.wait_writable(10); break;
      case can::WriteResult::kNoBuffers: std::this_thread::sleep_for(std::chrono::milliseconds(1)); break;
      case can::WriteResult::kLinkDown:
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        t.service(can::monotonic_us());
        break;
      case can::WriteResult::kFailed: return false;
    }
  }
  return false;
}

}  // namespace

int cmd_replay(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--can", "", true, false, "also send the frames on this SocketCAN interface, with the log's timing"},
      {"--speed", "", true, false, "with --can: time scale (default 1; 2 = twice as fast; 0 = no pauses)"},
      {"--grids", "", false, false, "draw each completed grid ('#' blocked, '+' uncertain, '.' free, ' ' unseen)"},
      {"--quiet", "-q", false, false, "only the summary"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet replay: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf(
        "usage: synet replay LOG [--can IFACE [--speed X]] [--grids] [--quiet]\n\n"
        "Reads a candump log (synet run --can log:FILE, or candump -L) and prints its commands, heartbeat\n"
        "changes and grids as the controller's decoder sees them, and every frame it rejects (CRC,\n"
        "counter, length). For the controller's GO/STOP decisions and timeouts on the same log, run\n"
        "synet-controller-sim --log LOG.\n\n%s",
        format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1) {
    std::fprintf(stderr, "synet replay: one candump log is required (see --help)\n");
    return 2;
  }
  double speed = 1.0;
  if (args.has("--speed")) {
    char* end = nullptr;
    speed = std::strtod(args.get("--speed").c_str(), &end);
    if (end == args.get("--speed").c_str() || *end != '\0' || !(speed >= 0) || speed > 1e6) {
      std::fprintf(stderr, "synet replay: --speed needs a number >= 0\n");
      return 2;
    }
  }
  auto reader = can::CandumpReader::open(args.positional[0]);
  if (!reader.ok()) {
    std::fprintf(stderr, "synet replay: %s\n", reader.status().to_string().c_str());
    return 1;
  }
  std::unique_ptr<can::Transport> bus;
  if (args.has("--can")) {
    if (args.get("--can").rfind("log:", 0) == 0) {
      std::fprintf(stderr, "synet replay: --can needs a CAN interface, not a log\n");
      return 2;
    }
    auto t = can::open_transport(args.get("--can"));
    if (!t.ok()) {
      std::fprintf(stderr, "synet replay: %s\n", t.status().to_string().c_str());
      return 1;
    }
    bus = std::move(*t);
    std::fprintf(stderr, "synet replay: sending on %s\n", bus->describe().c_str());
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  TrafficPrinter printer(args.has("--grids"), args.has("--quiet"));
  can::LoggedFrame lf;
  int64_t first_us = 0, last_us = 0;
  bool first = true;
  uint64_t sent = 0, unsent = 0;
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    auto more = (*reader)->next(lf);
    if (!more.ok()) {
      std::fprintf(stderr, "synet replay: %s\n", more.status().to_string().c_str());
      return 1;
    }
    if (!*more) break;
    if (first) first_us = lf.time_us, first = false;
    last_us = std::max(last_us, lf.time_us);
    const double t_ms = static_cast<double>(lf.time_us - first_us) / 1000.0;
    if (bus) {
      if (speed > 0) {
        const auto due = start + std::chrono::microseconds(static_cast<int64_t>(static_cast<double>(lf.time_us - first_us) / speed));
        std::this_thread::sleep_until(due);
      }
      if (send_frame(*bus, lf.frame))
        ++sent;
      else
        ++unsent;
    }
    printer.on_frame(lf, t_ms);
  }
  printer.summary(first ? 0.0 : static_cast<double>(last_us - first_us) / 1000.0);
  if (bus) {
    std::printf("replay: sent %" PRIu64 " frames on %s, %" PRIu64 " could not be sent\n", sent, args.get("--can").c_str(),
                unsent);
    if (unsent != 0) return 1;
  }
  return g_stop.load() ? 130 : 0;
}

}  // namespace synet::cli
