// Load-time buffers (platform/large_buffer.h): alignment, zero-filled pages
// for the mapped ones, every byte writable, and the heap / mapping split at
// kLargeBufferMin.
#include "platform/large_buffer.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace synet {
namespace {

TEST(LargeBuffer, AlignedAndWritableOnBothSidesOfTheThreshold) {
  for (size_t bytes : {size_t{1}, size_t{4096}, kLargeBufferMin - 64, kLargeBufferMin, kLargeBufferMin + 12345,
                       3 * kLargeBufferMin + 7}) {
    auto* p = static_cast<unsigned char*>(large_buffer_alloc(bytes));
    ASSERT_NE(p, nullptr) << bytes;
    const auto at = reinterpret_cast<uintptr_t>(p);
    EXPECT_EQ(at % 64, 0u) << bytes;
    if (bytes >= kLargeBufferMin) {
      // Its own mapping, on a huge-page boundary, fresh (zero) pages.
      EXPECT_EQ(at % kLargeBufferMin, 0u) << bytes;
      EXPECT_EQ(p[0], 0);
      EXPECT_EQ(p[bytes - 1], 0);
    }
    std::memset(p, 0xA5, bytes);  // every byte is ours (ASan / a fault would say otherwise)
    EXPECT_EQ(p[bytes / 2], 0xA5);
    large_buffer_free(p, bytes);
  }
  large_buffer_free(nullptr, kLargeBufferMin);  // a no-op, like free(nullptr)
}

TEST(LargeBuffer, ManyLiveAtOnceDoNotOverlap) {
  constexpr int kCount = 6;
  unsigned char* bufs[kCount];
  for (int i = 0; i < kCount; ++i) {
    bufs[i] = static_cast<unsigned char*>(large_buffer_alloc(kLargeBufferMin + 100 * static_cast<size_t>(i)));
    std::memset(bufs[i], i + 1, kLargeBufferMin + 100 * static_cast<size_t>(i));
  }
  for (int i = 0; i < kCount; ++i) {
    const size_t n = kLargeBufferMin + 100 * static_cast<size_t>(i);
    EXPECT_EQ(bufs[i][0], i + 1);
    EXPECT_EQ(bufs[i][n - 1], i + 1);
    large_buffer_free(bufs[i], n);
  }
}

}  // namespace
}  // namespace synet
