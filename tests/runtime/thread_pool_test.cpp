#include "thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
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

}  // namespace
}  // namespace synet
