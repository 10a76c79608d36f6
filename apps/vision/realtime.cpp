#include "realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace synet::app {

std::string pin_current_thread(int cpu) {
  if (cpu < 0) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  if (cpu >= CPU_SETSIZE) return "realtime.cpu " + std::to_string(cpu) + " is out of range; not pinned";
  CPU_SET(cpu, &set);
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (rc != 0) return "cannot pin to CPU " + std::to_string(cpu) + ": " + std::strerror(rc) + " (is it online and allowed?)";
  return {};
}

std::string set_fifo_priority(int priority) {
  if (priority <= 0) return {};
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == EPERM)
    return "SCHED_FIFO priority " + std::to_string(priority) +
           " not permitted (needs CAP_SYS_NICE or an rtprio limit in /etc/security/limits.conf); running with normal scheduling";
  if (rc != 0) return "SCHED_FIFO priority " + std::to_string(priority) + " failed: " + std::strerror(rc);
  return {};
}

std::string lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    return std::string("mlockall failed: ") + std::strerror(errno) +
           " (raise RLIMIT_MEMLOCK, e.g. 'ulimit -l unlimited', or grant CAP_IPC_LOCK); pages may fault in the loop";
  return {};
}

}  // namespace synet::app
