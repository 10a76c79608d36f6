// libFuzzer target for the candump-log line parser (what `synet replay` and
// synet-controller-sim --log read from files nobody vouches for): any input
// must give a frame or an error, never a crash; an accepted line must format
// back to a line that parses to the same frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "synet_bridge/candump_log.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace synet::can;
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  LoggedFrame f;
  if (!parse_candump_line(line, f).ok()) return 0;
  if (f.frame.len > f.frame.data.size()) std::abort();
  const std::string again = format_candump_line(f.frame, f.time_us, f.iface);
  LoggedFrame g;
  if (!parse_candump_line(again, g).ok()) std::abort();
  if (!(g.frame == f.frame) || g.time_us != f.time_us || g.iface != f.iface) std::abort();
  return 0;
}
