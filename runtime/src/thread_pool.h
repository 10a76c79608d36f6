// Fixed worker pool owned by a Session: threads are created once and reused by
// every run(). parallel_for splits [0, n) into contiguous, statically assigned
// chunks so that which thread computes which element never changes the result:
// kernels that write disjoint outputs are bit-identical for any thread count.
// parallel_for never allocates.
//
// Hand-off is a bounded spin, then a condition variable: a worker that has
// just finished a chunk polls for the next job for up to kSpinMicros before
// it sleeps, and the caller polls for the workers' completion likewise. A
// model run issues hundreds of parallel_for calls microseconds apart, and a
// futex wake-up costs tens of microseconds each; the bound keeps an idle
// session from burning a core.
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

  static constexpr int64_t kSpinMicros = 50;

  // Calls fn(begin, end) over disjoint chunks covering [0, n). Chunk t of T is
  // [n*t/T, n*(t+1)/T). Runs inline when n is small or the pool has one thread.
  // Not reentrant: a kernel must not call parallel_for from inside fn.
  void parallel_for(int64_t n, FunctionRef<void(int64_t, int64_t)> fn);

 private:
  void worker_loop(int index);

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::condition_variable done_;
  // Written by the caller before generation_ is bumped (release), read by
  // workers after they see the new generation (acquire).
  FunctionRef<void(int64_t, int64_t)>* job_ = nullptr;
  int64_t job_n_ = 0;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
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
