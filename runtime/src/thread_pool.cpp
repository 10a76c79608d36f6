#include "thread_pool.h"

#include <algorithm>
#include <chrono>

namespace synet {

ThreadPool::ThreadPool(int num_threads)
    : num_threads_(std::max(1, num_threads)), ranges_(new ItemRange[static_cast<size_t>(num_threads_)]) {
  workers_.reserve(static_cast<size_t>(num_threads_ - 1));
  for (int i = 1; i < num_threads_; ++i) workers_.emplace_back([this, i] { worker_loop(i); });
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

void ThreadPool::finish_one() {
  // Read before counting: once the last part is counted the caller may
  // start the next job and change the target.
  const int64_t target = job_parts_;
  if (finished_.fetch_add(1, std::memory_order_acq_rel) + 1 == target) {
    // The lock orders this notify after a caller that is about to wait.
    std::lock_guard<std::mutex> lock(mu_);
    done_.notify_one();
  }
}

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
    finish_one();
    s = state_.load(std::memory_order_acquire);
  }
}

namespace {
constexpr uint64_t kItemMask = 0xFFFF;
inline uint64_t item_word(uint32_t gen, int64_t front, int64_t back) {
  return (static_cast<uint64_t>(gen) << 32) | (static_cast<uint64_t>(front) << 16) | static_cast<uint64_t>(back);
}
}  // namespace

void ThreadPool::run_items(uint32_t gen, int self) {
  const uint64_t mine = static_cast<uint64_t>(gen) << 32;
  for (int k = 0; k < num_threads_; ++k) {
    const int owner = (self + k) % num_threads_;
    std::atomic<uint64_t>& word = ranges_[static_cast<size_t>(owner)].word;
    uint64_t w = word.load(std::memory_order_acquire);
    for (;;) {
      if ((w & ~kChunkMask) != mine) return;  // the job is over
      const int64_t front = static_cast<int64_t>((w >> 16) & kItemMask), back = static_cast<int64_t>(w & kItemMask);
      if (front >= back) break;
      // The owner takes its next item, anyone else the owner's last.
      const int64_t item = k == 0 ? front : back - 1;
      const uint64_t next = k == 0 ? item_word(gen, front + 1, back) : item_word(gen, front, back - 1);
      if (!word.compare_exchange_weak(w, next, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
      // The item is ours: the job cannot complete (nor item_job_ change) before we count it finished.
      (*item_job_)(item, self);
      finish_one();
      w = word.load(std::memory_order_acquire);
    }
  }
}

void ThreadPool::parallel_for(int64_t n, FunctionRef<void(int64_t, int64_t)> fn) {
  if (n <= 0) return;
  const int T = static_cast<int>(std::min<int64_t>(num_threads_, n));
  if (T <= 1) {
    fn(0, n);
    return;
  }
  if (n > num_threads_) {
    // More items than threads: pieces, each thread's own run of them first,
    // then the others' from the back. resnet50, lort_r18_psp and lraspp_mbv3
    // 2-7 % faster than with one chunk each (with the GEMM's pieces; in one
    // process, both orders), vit_b16 unchanged.
    const int64_t pieces = std::min<int64_t>(n, static_cast<int64_t>(num_threads_) * kPiecesPerThread);
    parallel_for_stealing(pieces, [&](int64_t p, int) {
      const int64_t b = n * p / pieces, e = n * (p + 1) / pieces;
      if (e > b) fn(b, e);
    });
    return;
  }
  job_ = &fn;
  item_job_ = nullptr;
  job_n_ = n;
  job_parts_ = num_threads_;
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

void ThreadPool::parallel_for_stealing(int64_t n, FunctionRef<void(int64_t, int)> fn) {
  if (n <= 0) return;
  if (num_threads_ <= 1 || n == 1 || n > kMaxItems) {
    for (int64_t i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  job_ = nullptr;
  item_job_ = &fn;
  job_n_ = n;
  job_parts_ = n;
  finished_.store(0, std::memory_order_relaxed);
  const uint32_t gen = static_cast<uint32_t>(state_.load(std::memory_order_relaxed) >> 32) + 1;
  for (int t = 0; t < num_threads_; ++t) {
    int64_t b, e;
    chunk(n, t, num_threads_, &b, &e);
    ranges_[static_cast<size_t>(t)].word.store(item_word(gen, b, e), std::memory_order_relaxed);
  }
  {
    // The chunk count past num_threads_: run_chunks of a late worker claims nothing.
    std::lock_guard<std::mutex> lock(mu_);
    state_.store((static_cast<uint64_t>(gen) << 32) | static_cast<uint64_t>(num_threads_), std::memory_order_release);
  }
  wake_.notify_all();
  run_items(gen, 0);
  auto all_done = [&] { return finished_.load(std::memory_order_acquire) == n; };
  if (!spin_until(all_done)) {
    std::unique_lock<std::mutex> lock(mu_);
    done_.wait(lock, all_done);
  }
  item_job_ = nullptr;
}

void ThreadPool::worker_loop(int self) {
  uint32_t seen = 0;
  for (;;) {
    auto has_job = [&] { return static_cast<uint32_t>(state_.load(std::memory_order_acquire) >> 32) != seen; };
    if (!spin_until(has_job)) {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return stop_ || has_job(); });
      if (stop_) return;
    }
    seen = static_cast<uint32_t>(state_.load(std::memory_order_acquire) >> 32);
    // Either kind: a claim on the other kind's state fails on its generation
    // or finds nothing left, so trying both is safe and cheap.
    run_chunks(seen);
    run_items(seen, self);
  }
}

}  // namespace synet
