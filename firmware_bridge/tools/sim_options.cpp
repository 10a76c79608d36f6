#include "sim_options.h"

#include <cstdlib>
#include <cstring>

#include "sbd_result.h"

namespace synet::can {

const char kSimUsage[] =
    "usage: synet-controller-sim (--can IFACE | --log FILE) [options]\n"
    "A motor controller stand-in built on the C99 decoder (firmware_bridge/decoder):\n"
    "prints every GO/STOP decision and why, the latency from the frame (or, for a\n"
    "timeout, from the last valid heartbeat/command) to the decision, rejected frames,\n"
    "completed grids and heartbeat changes.\n"
    "  --can IFACE                listen on a SocketCAN interface\n"
    "  --log FILE                 replay a candump log on its own timestamps\n"
    "  --heartbeat-timeout-ms N   (150)\n"
    "  --command-timeout-ms N     (300; 0 = not monitored)\n"
    "  --max-counter-delta N      accepted rolling-counter step (3)\n"
    "  --recover N                good heartbeats needed after a fault (3)\n"
    "  --duration-ms N            stop after N ms (default: until an expectation ends the run)\n"
    "  --expect-go                fail unless GO is reached\n"
    "  --expect-stop-within MS    after GO, end at the first STOP; fail if its latency\n"
    "                             exceeds MS or no STOP comes before --duration-ms\n"
    "  --expect-grids N           fail unless N grids complete\n"
    "  --expect-reject KIND[:N]   fail unless N (1) frames are rejected as KIND\n"
    "                             (length, crc, counter-repeat, counter-stale, unknown-id,\n"
    "                             field, grid-sequence); repeatable\n"
    "  --ready-file PATH          create PATH once listening\n"
    "  --no-grids, --no-rejects   do not print each grid / rejected frame\n"
    "exit: 0 ok, 1 error, 2 usage, 3 an expectation failed\n";

namespace {

bool parse_u32(const char* s, uint32_t& out) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(s, &end, 10);
  if (!*s || *end || v > 0xFFFFFFFFul) return false;
  out = static_cast<uint32_t>(v);
  return true;
}

}  // namespace

Status parse_sim_options(int argc, char** argv, SimOptions& opt, bool& help) {
  help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    auto number = [&](uint32_t& out) -> Status {
      const char* v = value();
      if (!v || !parse_u32(v, out)) return InvalidArgument(a + " needs a non-negative integer");
      return Status::Ok();
    };
    uint32_t n = 0;
    if (a == "-h" || a == "--help") {
      help = true;
      return Status::Ok();
    } else if (a == "--can" || a == "--log") {
      const char* v = value();
      if (!v) return InvalidArgument(a + " needs a value");
      (a == "--can" ? opt.iface : opt.log_path) = v;
    } else if (a == "--heartbeat-timeout-ms") {
      SYNET_RETURN_IF_ERROR(number(opt.heartbeat_timeout_ms));
    } else if (a == "--command-timeout-ms") {
      SYNET_RETURN_IF_ERROR(number(opt.command_timeout_ms));
    } else if (a == "--max-counter-delta") {
      SYNET_RETURN_IF_ERROR(number(opt.max_counter_delta));
    } else if (a == "--recover") {
      SYNET_RETURN_IF_ERROR(number(opt.recover));
    } else if (a == "--duration-ms") {
      SYNET_RETURN_IF_ERROR(number(n));
      opt.duration_ms = n;
    } else if (a == "--expect-go") {
      opt.expect_go = true;
    } else if (a == "--expect-stop-within") {
      SYNET_RETURN_IF_ERROR(number(n));
      opt.expect_stop_within_ms = n;
    } else if (a == "--expect-grids") {
      SYNET_RETURN_IF_ERROR(number(opt.expect_grids));
    } else if (a == "--expect-reject") {
      const char* v = value();
      if (!v) return InvalidArgument(a + " needs KIND[:N]");
      std::string kind = v;
      RejectExpectation e;
      if (const size_t colon = kind.find(':'); colon != std::string::npos) {
        if (!parse_u32(kind.c_str() + colon + 1, e.at_least)) return InvalidArgument("bad count in " + kind);
        kind.resize(colon);
      }
      e.result = -1;
      for (int r = SBD_REJECT_UNKNOWN_ID; r < SBD_RESULT_COUNT; ++r)
        if (kind == sbd_result_name(static_cast<sbd_result>(r))) e.result = r;
      if (e.result < 0) return InvalidArgument("unknown rejection kind '" + kind + "'");
      opt.expect_rejects.push_back(e);
    } else if (a == "--ready-file") {
      const char* v = value();
      if (!v) return InvalidArgument(a + " needs a path");
      opt.ready_file = v;
    } else if (a == "--no-grids") {
      opt.print_grids = false;
    } else if (a == "--no-rejects") {
      opt.print_rejects = false;
    } else {
      return InvalidArgument("unknown option '" + a + "'");
    }
  }
  if (opt.iface.empty() == opt.log_path.empty()) return InvalidArgument("give exactly one of --can IFACE and --log FILE");
  if (opt.heartbeat_timeout_ms == 0) return InvalidArgument("--heartbeat-timeout-ms must be > 0");
  if (opt.max_counter_delta == 0 || opt.max_counter_delta > 127) return InvalidArgument("--max-counter-delta: 1..127");
  if (opt.recover == 0 || opt.recover > 255) return InvalidArgument("--recover: 1..255");
  return Status::Ok();
}

}  // namespace synet::can
