#include "thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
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
  pool.parallel_for(10, [&](int64_t b, int64_t e) {
    (void)e;
    begins[static_cast<size_t>(calls++)] = b;
  });
  std::sort(begins.begin(), begins.end());
  EXPECT_EQ(begins, (std::vector<int64_t>{0, 3, 6}));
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

}  // namespace
}  // namespace synet
