// Real-time options for the inference thread. Each returns a warning the
// caller prints when the system does not permit it (no CAP_SYS_NICE,
// RLIMIT_MEMLOCK too low, CPU absent): the pipeline still runs, the user
// knows why its latency may not be steady.
#pragma once

#include <string>

namespace synet::app {

std::string pin_current_thread(int cpu);
std::string set_fifo_priority(int priority);
std::string lock_memory();

}  // namespace synet::app
