#include "thread_pool.h"

#include <algorithm>
#include <chrono>

namespace synet {

ThreadPool::ThreadPool(int num_threads) : num_threads_(std::max(1, num_threads)) {
  workers_.reserve(static_cast<size_t>(num_threads_ - 1));
  for (int i = 1; i < num_threads_; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#endif
}

// Polls done() for up to kSpinMicros; true when it became true.
template <class Done>
bool spin_until(Done done) {
  const auto limit = std::chrono::steady_clock::now() + std::chrono::microseconds(ThreadPool::kSpinMicros);
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      cpu_relax();
    }
    if (std::chrono::steady_clock::now() >= limit) return done();
  }
}

inline void chunk(int64_t n, int t, int T, int64_t* b, int64_t* e) {
  *b = n * t / T;
  *e = n * (t + 1) / T;
}

constexpr uint64_t kChunkMask = 0xFFFFFFFFu;
}  // namespace

void ThreadPool::run_chunks(uint32_t gen) {
  const uint64_t mine = static_cast<uint64_t>(gen) << 32;
  uint64_t s = state_.load(std::memory_order_acquire);
  for (;;) {
    if ((s & ~kChunkMask) != mine || static_cast<int>(s & kChunkMask) >= num_threads_) return;
    if (!state_.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
    // Chunk c is ours: the job cannot complete (nor job_ change) before we count it finished.
    const int c = static_cast<int>(s & kChunkMask);
    int64_t b, e;
    chunk(job_n_, c, num_threads_, &b, &e);
    if (e > b) (*job_)(b, e);
    if (finished_.fetch_add(1, std::memory_order_acq_rel) + 1 == num_threads_) {
      // The lock orders this notify after a caller that is about to wait.
      std::lock_guard<std::mutex> lock(mu_);
      done_.notify_one();
    }
    s = state_.load(std::memory_order_acquire);
  }
}

void ThreadPool::parallel_for(int64_t n, FunctionRef<void(int64_t, int64_t)> fn) {
  if (n <= 0) return;
  const int T = static_cast<int>(std::min<int64_t>(num_threads_, n));
  if (T <= 1) {
    fn(0, n);
    return;
  }
  job_ = &fn;
  job_n_ = n;
  finished_.store(0, std::memory_order_relaxed);
  const uint32_t gen = static_cast<uint32_t>(state_.load(std::memory_order_relaxed) >> 32) + 1;
  {
    // Under the lock so a worker about to sleep cannot miss the new job.
    std::lock_guard<std::mutex> lock(mu_);
    state_.store(static_cast<uint64_t>(gen) << 32, std::memory_order_release);
  }
  wake_.notify_all();
  run_chunks(gen);  // the caller works too, from chunk 0
  auto all_done = [this] { return finished_.load(std::memory_order_acquire) == num_threads_; };
  if (!spin_until(all_done)) {
    std::unique_lock<std::mutex> lock(mu_);
    done_.wait(lock, all_done);
  }
  job_ = nullptr;
}

void ThreadPool::worker_loop() {
  uint32_t seen = 0;
  for (;;) {
    auto has_job = [&] { return static_cast<uint32_t>(state_.load(std::memory_order_acquire) >> 32) != seen; };
    if (!spin_until(has_job)) {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return stop_ || has_job(); });
      if (stop_) return;
    }
    seen = static_cast<uint32_t>(state_.load(std::memory_order_acquire) >> 32);
    run_chunks(seen);
  }
}

}  // namespace synet
