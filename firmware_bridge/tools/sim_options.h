// Command line of synet-controller-sim.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synet/status.h"

namespace synet::can {

struct RejectExpectation {
  int result = 0;  // sbd_result
  uint32_t at_least = 1;
};

struct SimOptions {
  std::string iface;     // --can
  std::string log_path;  // --log
  uint32_t heartbeat_timeout_ms = 150;
  uint32_t command_timeout_ms = 300;
  uint32_t max_counter_delta = 3;
  uint32_t recover = 3;
  int64_t duration_ms = 0;  // 0 = no limit
  bool expect_go = false;
  int64_t expect_stop_within_ms = -1;  // < 0: not expected
  uint32_t expect_grids = 0;
  std::vector<RejectExpectation> expect_rejects;
  std::string ready_file;
  bool print_grids = true;
  bool print_rejects = true;
};

extern const char kSimUsage[];

// Parses argv; a Status for bad arguments. help is set for -h/--help.
Status parse_sim_options(int argc, char** argv, SimOptions& opt, bool& help);

}  // namespace synet::can
