// Fixed worker pool owned by a Session: threads are created once and reused by
// every run(). parallel_for splits [0, n) into one contiguous chunk per pool
// thread, fixed by index (chunk t of T is [n*t/T, n*(t+1)/T)), so the
// partition never depends on scheduling: kernels that write disjoint outputs
// are bit-identical for any thread count. parallel_for never allocates.
//
// Chunks are claimed, not assigned: the caller and the workers each take
// the next unclaimed chunk until none is left. A worker that the OS has not
// scheduled yet (asleep, or its core busy with another process) then costs
// the run that worker's chunk done by someone else, not a wait of a whole
// scheduler time slice -- the tail latency of a frame on a loaded board.
//
// Hand-off is a bounded spin, then a condition variable: a worker that has
// just finished a chunk polls for the next job for up to kSpinMicros before
// it sleeps, and the caller polls for the chunks' completion likewise. A
// model run issues hundreds of parallel_for calls microseconds apart, and a
// futex wake-up costs tens of microseconds each; the bound keeps an idle
// session from burning a core. 500 us, not 50: the gaps between parallel ops
// (a single-threaded op, resnet50's 0.3 ms classifier GEMV) outlasted 50 us,
// and resnet50 made 24 context switches per run (1-2 with 500 us; 1-2 %
// faster in alternated runs). After a run the worker spins at most 0.5 ms:
// under 2 % of a core at 10 frames a second.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "function_ref.h"

namespace synet {

class ThreadPool {
 public:
  // `num_threads` counts the calling thread: 1 means no workers.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  static constexpr int64_t kSpinMicros = 500;

  // Calls fn(begin, end) over disjoint chunks covering [0, n). Chunk t of T is
  // [n*t/T, n*(t+1)/T). Runs inline when n is small or the pool has one thread.
  // Not reentrant: a kernel must not call parallel_for from inside fn.
  void parallel_for(int64_t n, FunctionRef<void(int64_t, int64_t)> fn);

 private:
  void worker_loop();
  // Claims and runs chunks of job `gen` until none is left.
  void run_chunks(uint32_t gen);

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::condition_variable done_;
  // Written by the caller before the job is published in state_ (release),
  // read by a worker only after it has claimed a chunk of that job (acquire).
  FunctionRef<void(int64_t, int64_t)>* job_ = nullptr;
  int64_t job_n_ = 0;
  // (job generation << 32) | next unclaimed chunk. One word, so that a worker
  // that wakes late, holding an old generation, can never claim a chunk of a
  // newer job (the compare-and-swap fails on the generation).
  std::atomic<uint64_t> state_{0};
  std::atomic<int> finished_{0};  // chunks of the current job done
  bool stop_ = false;  // guarded by mu_
};

// Helper for kernels: run fn over [0, n) on `pool` if non-null, else inline.
inline void parallel_for(ThreadPool* pool, int64_t n, FunctionRef<void(int64_t, int64_t)> fn) {
  if (pool == nullptr || pool->num_threads() <= 1 || n <= 1) {
    if (n > 0) fn(0, n);
    return;
  }
  pool->parallel_for(n, fn);
}

}  // namespace synet
