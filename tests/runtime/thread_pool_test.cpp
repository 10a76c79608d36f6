#include "thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <utility>
#include <thread>
#include <algorithm>
#include <vector>

namespace synet {
namespace {

TEST(ThreadPool, CoversRangeExactlyOnce) {
  for (int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads);
    for (int64_t n : {0, 1, 2, 7, 1000}) {
      std::vector<int> hits(static_cast<size_t>(n), 0);
      for (int rep = 0; rep < 3; ++rep) {
        pool.parallel_for(n, [&](int64_t b, int64_t e) {
          for (int64_t i = b; i < e; ++i) hits[static_cast<size_t>(i)]++;
        });
      }
      for (int h : hits) EXPECT_EQ(h, 3) << "threads=" << threads << " n=" << n;
    }
  }
}

TEST(ThreadPool, ChunksAreFixedByIndex) {
  ThreadPool pool(3);
  std::vector<int64_t> begins(3, -1);
  std::atomic<int> calls{0};
  pool.parallel_for(3, [&](int64_t b, int64_t e) {
    EXPECT_EQ(e, b + 1);
    begins[static_cast<size_t>(calls++)] = b;
  });
  std::sort(begins.begin(), begins.end());
  EXPECT_EQ(begins, (std::vector<int64_t>{0, 1, 2}));
}

// More items than threads: min(n, 8 T) pieces [n*p/P, n*(p+1)/P), the same
// whoever runs them.
TEST(ThreadPool, PiecesDependOnlyOnTheCounts) {
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    for (int64_t n : {int64_t{10}, int64_t{1000}}) {
      const int64_t pieces = std::min<int64_t>(n, threads * ThreadPool::kPiecesPerThread);
      for (int rep = 0; rep < 5; ++rep) {
        std::mutex mu;
        std::vector<std::pair<int64_t, int64_t>> got;
        pool.parallel_for(n, [&](int64_t b, int64_t e) {
          std::lock_guard<std::mutex> lock(mu);
          got.emplace_back(b, e);
        });
        std::sort(got.begin(), got.end());
        ASSERT_EQ(static_cast<int64_t>(got.size()), pieces) << threads << " threads, n " << n;
        for (int64_t p = 0; p < pieces; ++p) {
          EXPECT_EQ(got[static_cast<size_t>(p)].first, n * p / pieces);
          EXPECT_EQ(got[static_cast<size_t>(p)].second, n * (p + 1) / pieces);
        }
      }
    }
  }
}

// Thousands of jobs microseconds apart: a worker that wakes late must never
// run a chunk of a job it did not claim (generation + chunk in one atomic),
// and every chunk of every job runs exactly once.
TEST(ThreadPool, BackToBackJobsRunEachChunkOnce) {
  for (int threads : {2, 4}) {
    ThreadPool pool(threads);
    std::vector<int> hits(64, 0);
    int64_t expected = 0;
    for (int rep = 0; rep < 20000; ++rep) {
      const int64_t n = 2 + rep % 17;
      expected += n;
      pool.parallel_for(n, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) hits[static_cast<size_t>(i)]++;
      });
      if (rep % 4999 == 0) {  // now and then a pause long enough for the workers to sleep
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    }
    int64_t total = 0;
    for (int h : hits) total += h;
    EXPECT_EQ(total, expected) << "threads=" << threads;
  }
}

TEST(ThreadPoolStealing, RunsEachItemOnceOnAThreadOfThePool) {
  for (int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads);
    for (int64_t n : {0, 1, 2, 7, 64, 1000}) {
      std::vector<std::atomic<int>> hits(static_cast<size_t>(n));
      std::atomic<int> bad_thread{0};
      for (int rep = 0; rep < 3; ++rep) {
        parallel_for_stealing(&pool, n, [&](int64_t i, int t) {
          if (t < 0 || t >= threads) bad_thread++;
          hits[static_cast<size_t>(i)]++;
        });
      }
      for (const auto& h : hits) EXPECT_EQ(h.load(), 3) << "threads=" << threads << " n=" << n;
      EXPECT_EQ(bad_thread.load(), 0) << "threads=" << threads << " n=" << n;
    }
  }
}

// Two calls that share a thread index never run at once, so per-thread
// scratch indexed by it is never shared.
TEST(ThreadPoolStealing, AThreadIndexRunsOneItemAtATime) {
  ThreadPool pool(3);
  std::vector<std::atomic<int>> busy(3);
  std::atomic<int> overlaps{0};
  for (int rep = 0; rep < 200; ++rep) {
    pool.parallel_for_stealing(48, [&](int64_t, int t) {
      if (busy[static_cast<size_t>(t)]++ != 0) overlaps++;
      std::atomic<int> spin{0};
      while (spin.fetch_add(1, std::memory_order_relaxed) < 200) {
      }
      busy[static_cast<size_t>(t)]--;
    });
  }
  EXPECT_EQ(overlaps.load(), 0);
}

// A thread held up in its first item: the other takes the rest of its share
// from the back. Without stealing the caller could run only its own four
// items, and the held item would wait (up to 10 s) for seven.
TEST(ThreadPoolStealing, TheFreeThreadTakesTheHeldThreadsItems) {
  ThreadPool pool(2);
  std::atomic<int> by_caller{0}, held{0}, by_worker{0};
  pool.parallel_for_stealing(8, [&](int64_t, int t) {
    if (t == 0) {
      by_caller++;
      return;
    }
    by_worker++;
    if (held++ == 0) {
      const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (by_caller.load() < 7 && std::chrono::steady_clock::now() < limit) std::this_thread::yield();
    }
  });
  EXPECT_EQ(by_caller.load() + by_worker.load(), 8);
  // If the worker started at all, it ran only the item it was held in.
  if (by_worker.load() > 0) {
    EXPECT_EQ(by_caller.load(), 7);
  }
}

// Both kinds of job back to back, microseconds apart: a worker still in one
// must never claim a part of the next (the generation is in every claim).
TEST(ThreadPoolStealing, MixedBackToBackJobsRunEachPartOnce) {
  for (int threads : {2, 4}) {
    ThreadPool pool(threads);
    std::vector<std::atomic<int>> hits(64);
    int64_t expected = 0;
    for (int rep = 0; rep < 20000; ++rep) {
      const int64_t n = 2 + rep % 17;
      expected += n;
      if (rep % 3 == 0) {
        pool.parallel_for(n, [&](int64_t b, int64_t e) {
          for (int64_t i = b; i < e; ++i) hits[static_cast<size_t>(i)]++;
        });
      } else {
        pool.parallel_for_stealing(n, [&](int64_t i, int) { hits[static_cast<size_t>(i)]++; });
      }
      if (rep % 4999 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    int64_t total = 0;
    for (const auto& h : hits) total += h.load();
    EXPECT_EQ(total, expected) << "threads=" << threads;
  }
}

}  // namespace
}  // namespace synet
