// Fixed worker pool owned by a Session: threads are created once and reused by
// every run(). parallel_for never allocates.
//
// parallel_for(n, fn) with n up to the thread count runs one chunk per
// thread, chunk t of T being [n*t/T, n*(t+1)/T); the kernels that split
// their own work into per-thread shares call it so. Chunks are claimed, not
// assigned: the caller and the workers each take the next unclaimed chunk
// until none is left, so a worker the OS has not scheduled yet (asleep, or
// its core busy with another process) costs the run that worker's chunk
// done by someone else, not a wait of a whole scheduler time slice.
//
// With more items than threads, [0, n) is cut into min(n, 8 T) pieces
// [n*p/P, n*(p+1)/P) and each thread takes the pieces of its own run of
// P / T from the front, then the others' from the back
// (parallel_for_stealing): locality as with one chunk each while the
// threads keep pace, and the tail of a slow thread's share done by a fast
// one when they do not. The pieces depend only on n and T, never on who
// runs them, so kernels that write disjoint outputs stay bit-identical for
// any thread count and from run to run.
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
#include <memory>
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

  // Calls fn(begin, end) over disjoint ranges covering [0, n): one chunk per
  // thread when n <= T, else pieces as above. Runs inline when n is 1 or the
  // pool has one thread. Not reentrant: a kernel must not call parallel_for
  // from inside fn.
  static constexpr int64_t kPiecesPerThread = 8;
  void parallel_for(int64_t n, FunctionRef<void(int64_t, int64_t)> fn);

  // Calls fn(item, thread) once for each item of [0, n), n <= kMaxItems.
  // Thread t (0: the caller, t: worker t) owns the items [n*t/T, n*(t+1)/T)
  // and takes them from the front; when its own are done it takes items
  // from the back of the others'. `thread` is the executing thread's index,
  // unique among the calls running at once (for per-thread scratch). On
  // this VM one vCPU runs 4-18 % slower than the other under the same work,
  // and a board's cores are shared with other processes: equal static
  // shares then end on the slower thread, here the faster one takes over
  // the tail a piece at a time. The split of the items, not of the work
  // inside one, changes; kernels whose items write disjoint outputs get the
  // same bits whoever runs them. Not reentrant, like parallel_for.
  static constexpr int64_t kMaxItems = 0xFFFF;
  void parallel_for_stealing(int64_t n, FunctionRef<void(int64_t, int)> fn);

 private:
  void worker_loop(int self);
  // Claims and runs chunks of job `gen` until none is left.
  void run_chunks(uint32_t gen);
  // Runs job `gen`'s items: thread `self`'s own from the front, then the
  // others' from the back.
  void run_items(uint32_t gen, int self);
  // Counts one finished chunk or item; wakes the caller after the last.
  void finish_one();

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::condition_variable done_;
  // Written by the caller before the job is published in state_ (release),
  // read by a worker only after it has claimed a chunk of that job (acquire).
  FunctionRef<void(int64_t, int64_t)>* job_ = nullptr;
  FunctionRef<void(int64_t, int)>* item_job_ = nullptr;  // parallel_for_stealing's fn
  int64_t job_n_ = 0;
  int64_t job_parts_ = 0;  // chunks or items in the job, finished_'s target
  // Per thread, for a parallel_for_stealing job: (gen << 32) | (front << 16)
  // | back, its items still unclaimed being [front, back). The generation
  // makes a claim by a thread still running an older job fail. One cache
  // line each: the owner updates its word once per item.
  struct alignas(64) ItemRange {
    std::atomic<uint64_t> word{0};
  };
  std::unique_ptr<ItemRange[]> ranges_;
  // (job generation << 32) | next unclaimed chunk. One word, so that a worker
  // that wakes late, holding an old generation, can never claim a chunk of a
  // newer job (the compare-and-swap fails on the generation).
  std::atomic<uint64_t> state_{0};
  std::atomic<int> finished_{0};  // chunks or items of the current job done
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

// Helper for kernels: parallel_for_stealing on `pool` if it has threads,
// else every item inline as thread 0.
inline void parallel_for_stealing(ThreadPool* pool, int64_t n, FunctionRef<void(int64_t, int)> fn) {
  if (pool == nullptr || pool->num_threads() <= 1 || n <= 1) {
    for (int64_t i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  pool->parallel_for_stealing(n, fn);
}

}  // namespace synet
