// for_each_share_rect (common/tile_split.h): the threads' rectangles cover
// every C tile exactly once, each share is within one tile of the others,
// and whole N panels come out when they divide evenly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "common/tile_split.h"

namespace synet {
namespace {

TEST(TileSplit, SharesCoverEveryTileOnceAndBalance) {
  for (int64_t mp : {1, 2, 3, 7, 64})
    for (int64_t np : {1, 2, 5, 11, 25})
      for (int64_t tc : {1, 2, 3, 4, 8}) {
        std::vector<int> owner(static_cast<size_t>(mp * np), -1);
        std::vector<int64_t> share(static_cast<size_t>(tc), 0);
        for (int64_t t = 0; t < tc; ++t)
          for_each_share_rect(mp, np, t, tc, [&](int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
            ASSERT_TRUE(0 <= p0 && p0 < p1 && p1 <= mp && 0 <= q0 && q0 < q1 && q1 <= np);
            for (int64_t q = q0; q < q1; ++q)
              for (int64_t p = p0; p < p1; ++p) {
                int& o = owner[static_cast<size_t>(q * mp + p)];
                ASSERT_EQ(o, -1) << "tile (" << p << ", " << q << ") twice";
                o = static_cast<int>(t);
                ++share[static_cast<size_t>(t)];
              }
          });
        for (int o : owner) ASSERT_GE(o, 0) << mp << "x" << np << " over " << tc;
        const auto [lo, hi] = std::minmax_element(share.begin(), share.end());
        EXPECT_LE(*hi - *lo, 1) << mp << "x" << np << " over " << tc;
      }
}

TEST(TileSplit, WholePanelsWhenTheyDivide) {
  int calls = 0;
  for_each_share_rect(7, 10, 1, 2, [&](int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
    ++calls;
    EXPECT_EQ(p0, 0);
    EXPECT_EQ(p1, 7);
    EXPECT_EQ(q0, 5);
    EXPECT_EQ(q1, 10);
  });
  EXPECT_EQ(calls, 1);
  // 25 panels of 8 M panels over 2 threads: 12 whole panels, then half of panel 12.
  std::vector<int64_t> rects;
  for_each_share_rect(8, 25, 0, 2, [&](int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
    rects.insert(rects.end(), {p0, p1, q0, q1});
  });
  EXPECT_EQ(rects, (std::vector<int64_t>{0, 8, 0, 12, 0, 4, 12, 13}));
}

}  // namespace
}  // namespace synet
