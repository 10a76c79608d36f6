// synet-controller-sim: a motor controller stand-in. Feeds every frame from a
// CAN interface (or a candump log) to the C99 decoder and prints what a
// controller would decide: GO/STOP and why, the latency from the evidence
// to the decision, rejected frames, grids and heartbeat changes.
#include <signal.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>

#include "sbd_decoder.h"
#include "sim_options.h"
#include "synet_bridge/candump_log.h"
#include "synet_bridge/message_text.h"
#include "synet_bridge/socketcan_receiver.h"
#include "synet_bridge/transport.h"

namespace synet::can {
namespace {

volatile sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

class Sim {
 public:
  explicit Sim(const SimOptions& o) : opt_(o), live_(o.log_path.empty()) {}

  Status init() {
    sbd_config cfg;
    cfg.heartbeat_timeout = opt_.heartbeat_timeout_ms * 1000u;  // decoder time: microseconds
    cfg.command_timeout = opt_.command_timeout_ms * 1000u;
    cfg.max_counter_delta = static_cast<uint8_t>(opt_.max_counter_delta);
    cfg.recover_heartbeats = static_cast<uint8_t>(opt_.recover);
    if (sbd_init(&dec_, &cfg) != 0) return InvalidArgument("decoder configuration out of range");
    return Status::Ok();
  }

  // t_us: microseconds since the start of the run; rx_rt_us: kernel (or log) receive time.
  void on_frame(const CanFrame& f, int64_t t_us, int64_t rx_rt_us) {
    if (f.id & kCanErrFlag) {
      error_frames_++;
      std::printf("[%10.3f ms] CAN error frame class=0x%08" PRIX32 " data[1]=0x%02X\n", t_us / 1000.0,
                  f.id & kCanEffMask, f.data[1]);
      return;
    }
    const sbd_result r = sbd_on_frame(&dec_, f.id, f.data.data(), f.len, static_cast<uint32_t>(t_us));
    last_frame_t_ = static_cast<uint32_t>(t_us);
    last_frame_rt_ = rx_rt_us;
    if (SBD_IS_REJECT(r) && opt_.print_rejects)
      std::printf("[%10.3f ms] REJECT id=0x%03" PRIX32 " len=%u %s\n", t_us / 1000.0, f.id & kCanEffMask, f.len,
                  sbd_result_name(r));
    if (r == SBD_GRID_COMPLETE && opt_.print_grids) print_grid(t_us);
    if (r == SBD_ACCEPTED && (f.id == SBP_ID_HEARTBEAT)) print_heartbeat_change(t_us);
    poll(t_us);
  }

  void poll(int64_t t_us) {
    const sbd_decision d = sbd_poll(&dec_, static_cast<uint32_t>(t_us));
    if (!d.changed) return;
    const double t_ms = t_us / 1000.0;
    if (!d.stop) {
      std::printf("[%10.3f ms] GO\n", t_ms);
      seen_go_ = true;
      was_go_ = true;
      return;
    }
    const bool transition = was_go_;
    was_go_ = false;
    const double latency_ms = static_cast<uint32_t>(d.since - d.cause_time) / 1000.0;
    std::string line = "STOP why=" + why_text(d.why);
    char buf[200];
    if (transition) {
      std::snprintf(buf, sizeof buf, " latency=%.3fms", latency_ms);
      line += buf;
      if (live_) {  // wall clock of the decision, to compare with events elsewhere on the host
        std::snprintf(buf, sizeof buf, " at_realtime=%.6f", realtime_us() / 1e6);
        line += buf;
      }
      if (d.why & (SBD_WHY_HEARTBEAT_TIMEOUT | SBD_WHY_COMMAND_TIMEOUT)) {
        line += " (since the last valid frame)";
      } else if (d.cause_time == last_frame_t_) {
        // The frame just received caused it: report its receive time (the
        // kernel's, live), comparable with the sender's clock on one host.
        std::snprintf(buf, sizeof buf, " rx_realtime=%.6f", last_frame_rt_ / 1e6);
        line += buf;
        if (live_) {
          std::snprintf(buf, sizeof buf, " kernel_rx_to_decision=%.3fms", (realtime_us() - last_frame_rt_) / 1000.0);
          line += buf;
        }
      }
      if (!stop_after_go_) {
        stop_after_go_ = true;
        stop_latency_ms_ = latency_ms;
      }
    }
    if ((d.why & SBD_WHY_COMMAND_STOP) && sbd_last_command(&dec_)) {
      const sbd_command* c = sbd_last_command(&dec_);
      std::snprintf(buf, sizeof buf, " command: reasons=%s source_frame=%u obstacle=", stop_reasons_text(c->reasons).c_str(),
                    c->source_frame);
      line += buf;
      if (c->obstacle_dm == SBP_OBSTACLE_NONE) {
        line += "none";
      } else {
        std::snprintf(buf, sizeof buf, "%.1fm", c->obstacle_dm / 10.0);
        line += buf;
      }
    }
    std::printf("[%10.3f ms] %s\n", t_ms, line.c_str());
  }

  // An expectation has been decided: the run may end.
  bool done() const { return opt_.expect_stop_within_ms >= 0 && stop_after_go_; }

  int finish(bool duration_over) {
    const sbd_stats* s = sbd_get_stats(&dec_);
    std::string rej;
    for (int r = SBD_REJECT_UNKNOWN_ID; r < SBD_RESULT_COUNT; ++r) {
      if (!s->results[r]) continue;
      if (!rej.empty()) rej += ' ';
      rej += sbd_result_name(static_cast<sbd_result>(r));
      rej += '=';
      rej += std::to_string(s->results[r]);
    }
    std::string final_text = "GO";
    if (dec_.decision.stop) {
      final_text = "STOP(";
      final_text += why_text(dec_.decision.why);
      final_text += ')';
    }
    std::printf("summary: frames=%u accepted=%u rejected={%s} heartbeats=%u commands=%u grids=%u "
                "grids_dropped=%u stops=%u error_frames=%u final=%s\n",
                s->frames, s->results[SBD_ACCEPTED] + s->results[SBD_GRID_COMPLETE], rej.c_str(), s->heartbeats,
                s->commands, s->grids_completed, s->grids_dropped, s->stops, error_frames_,
                final_text.c_str());
    int rc = 0;
    auto fail = [&](const std::string& m) {
      std::printf("EXPECTATION FAILED: %s\n", m.c_str());
      rc = 3;
    };
    if (opt_.expect_go && !seen_go_) fail("never reached GO");
    if (opt_.expect_stop_within_ms >= 0) {
      if (!stop_after_go_)
        fail(std::string("no STOP after GO") + (duration_over ? " within --duration-ms" : ""));
      else if (stop_latency_ms_ > static_cast<double>(opt_.expect_stop_within_ms))
        fail("STOP latency " + std::to_string(stop_latency_ms_) + " ms > " + std::to_string(opt_.expect_stop_within_ms) +
             " ms");
      else
        std::printf("expectation met: STOP %.3f ms after its cause (limit %" PRId64 " ms)\n", stop_latency_ms_,
                    opt_.expect_stop_within_ms);
    }
    if (s->grids_completed < opt_.expect_grids)
      fail(std::to_string(s->grids_completed) + " grids completed, expected " + std::to_string(opt_.expect_grids));
    for (const RejectExpectation& e : opt_.expect_rejects)
      if (s->results[e.result] < e.at_least)
        fail(std::to_string(s->results[e.result]) + " frames rejected as " +
             sbd_result_name(static_cast<sbd_result>(e.result)) + ", expected >= " + std::to_string(e.at_least));
    return rc;
  }

 private:
  void print_grid(int64_t t_us) {
    const sbd_grid* g = sbd_last_grid(&dec_);
    unsigned invalid = 0, blocked = 0, sum = 0, valid = 0;
    for (unsigned r = 0; r < g->rows; ++r)
      for (unsigned c = 0; c < g->cols; ++c) {
        const uint8_t v = sbd_grid_cell(g, r, c);
        if (v == SBP_CELL_INVALID) {
          ++invalid;
          continue;
        }
        ++valid;
        sum += v;
        if (v < 7) ++blocked;
      }
    std::printf("[%10.3f ms] GRID seq=%u %ux%u %s %s source_frame=%u blocked=%u invalid=%u mean=%.2f\n",
                t_us / 1000.0, g->seq, g->rows, g->cols, g->kind == SBP_GRID_KIND_GROUND ? "ground" : "image",
                g->layout == SBP_GRID_LAYOUT_FD ? "fd" : "classic", g->source_frame, blocked, invalid,
                valid ? double(sum) / valid : 0.0);
  }

  void print_heartbeat_change(int64_t t_us) {
    const sbd_heartbeat* h = sbd_last_heartbeat(&dec_);
    const unsigned key = h->state | (h->can_faults << 4) | (unsigned{h->faults} << 8) | (unsigned{h->model_id} << 16);
    if (have_hb_key_ && key == hb_key_) return;
    have_hb_key_ = true;
    hb_key_ = key;
    std::printf("[%10.3f ms] HEARTBEAT state=%s faults=0x%02X can_faults=0x%02X frame=%u latency=%ums misses=%u model=%u\n",
                t_us / 1000.0, state_text(h->state), h->faults, h->can_faults, h->frame, h->latency_ms,
                h->deadline_misses, h->model_id);
  }

  SimOptions opt_;
  bool live_;  // SocketCAN (else a log replay on the log's clock)
  sbd_decoder dec_;
  bool seen_go_ = false, was_go_ = false, stop_after_go_ = false;
  double stop_latency_ms_ = 0;
  uint32_t last_frame_t_ = 0;
  int64_t last_frame_rt_ = 0;
  uint32_t error_frames_ = 0;
  bool have_hb_key_ = false;
  unsigned hb_key_ = 0;
};

int run_socketcan(const SimOptions& opt, Sim& sim) {
  auto rx = SocketCanReceiver::open(opt.iface);
  if (!rx.ok()) {
    std::fprintf(stderr, "synet-controller-sim: %s\n", rx.status().to_string().c_str());
    return 1;
  }
  std::printf("listening on %s (%s)\n", opt.iface.c_str(), (*rx)->fd_mode() ? "CAN FD" : "classic CAN");
  if (!opt.ready_file.empty()) {
    if (std::FILE* f = std::fopen(opt.ready_file.c_str(), "w")) std::fclose(f);
  }
  const int64_t t0 = monotonic_us();
  bool link_reported = false;
  for (;;) {
    const int64_t now = monotonic_us() - t0;
    if (g_interrupted || sim.done()) return sim.finish(false);
    if (opt.duration_ms > 0 && now >= opt.duration_ms * 1000) return sim.finish(true);
    CanFrame f;
    int64_t rt = 0;
    auto got = (*rx)->receive(f, rt, 2);
    if (!got.ok()) {
      std::fprintf(stderr, "synet-controller-sim: %s\n", got.status().to_string().c_str());
      return 1;
    }
    const int64_t t = monotonic_us() - t0;
    if ((*rx)->link_down() != link_reported) {
      link_reported = (*rx)->link_down();
      std::printf("[%10.3f ms] interface %s\n", t / 1000.0, link_reported ? "DOWN" : "up again");
    }
    if (*got)
      sim.on_frame(f, t, rt);
    else
      sim.poll(t);
  }
}

int run_log(const SimOptions& opt, Sim& sim) {
  auto reader = CandumpReader::open(opt.log_path);
  if (!reader.ok()) {
    std::fprintf(stderr, "synet-controller-sim: %s\n", reader.status().to_string().c_str());
    return 1;
  }
  LoggedFrame lf;
  bool first = true;
  int64_t t0 = 0, last = 0;
  // Between frames, poll once per simulated millisecond (so timeouts show up
  // where they would have happened live).
  auto advance_to = [&](int64_t t) {
    int steps = 0;
    for (int64_t p = last + 1000; p < t && steps < 100000; p += 1000, ++steps) sim.poll(p);
  };
  for (;;) {
    auto more = (*reader)->next(lf);
    if (!more.ok()) {
      std::fprintf(stderr, "synet-controller-sim: %s\n", more.status().to_string().c_str());
      return 1;
    }
    if (!*more) break;
    if (first) {
      t0 = lf.time_us;
      first = false;
    }
    const int64_t t = lf.time_us - t0;
    if (t < last) {
      std::fprintf(stderr, "synet-controller-sim: %s:%zu: timestamps go backwards\n", opt.log_path.c_str(),
                   (*reader)->line_number());
      return 1;
    }
    advance_to(t);
    sim.on_frame(lf.frame, t, lf.time_us);
    last = t;
    if (sim.done()) return sim.finish(false);
    if (opt.duration_ms > 0 && t >= opt.duration_ms * 1000) return sim.finish(true);
  }
  // The log ends: the sender is gone from here on.
  const int64_t tail = 2 * int64_t{std::max(opt.heartbeat_timeout_ms, opt.command_timeout_ms)} * 1000;
  advance_to(last + tail);
  return sim.finish(false);
}

}  // namespace
}  // namespace synet::can

int main(int argc, char** argv) {
  using namespace synet::can;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  SimOptions opt;
  bool help = false;
  if (synet::Status st = parse_sim_options(argc, argv, opt, help); !st.ok()) {
    std::fprintf(stderr, "synet-controller-sim: %s\n%s", st.message().c_str(), kSimUsage);
    return 2;
  }
  if (help) {
    std::fputs(kSimUsage, stdout);
    return 0;
  }
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;  // no SA_RESTART: poll() returns with EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  Sim sim(opt);
  if (synet::Status st = sim.init(); !st.ok()) {
    std::fprintf(stderr, "synet-controller-sim: %s\n", st.message().c_str());
    return 2;
  }
  return opt.log_path.empty() ? run_socketcan(opt, sim) : run_log(opt, sim);
}
