#include "deploy/crc32c.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace synet {
namespace {

TEST(Crc32c, KnownVectors) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32c(s.data(), s.size()), 0xE3069283u);
  EXPECT_EQ(crc32c(nullptr, 0), 0u);
  // RFC 3720 (iSCSI) appendix B.4 vectors.
  std::vector<uint8_t> zeros(32, 0), ones(32, 0xFF), inc(32), dec(32);
  for (int i = 0; i < 32; ++i) {
    inc[static_cast<size_t>(i)] = static_cast<uint8_t>(i);
    dec[static_cast<size_t>(i)] = static_cast<uint8_t>(31 - i);
  }
  EXPECT_EQ(crc32c(zeros.data(), 32), 0x8A9136AAu);
  EXPECT_EQ(crc32c(ones.data(), 32), 0x62A8AB43u);
  EXPECT_EQ(crc32c(inc.data(), 32), 0x46DD794Eu);
  EXPECT_EQ(crc32c(dec.data(), 32), 0x113FDB5Cu);
}

TEST(Crc32c, ExtendMatchesOneShotAtEverySplitAndAlignment) {
  std::vector<uint8_t> buf(300);
  uint32_t x = 12345;
  for (auto& b : buf) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<uint8_t>(x >> 24);
  }
  // Bytewise reference: the slicing-by-8 loop must agree with it at any
  // start offset and length.
  const auto reference = [](const uint8_t* p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
      c ^= p[i];
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    }
    return ~c;
  };
  for (size_t start = 0; start < 9; ++start)
    for (size_t n = 0; n + start <= 40; ++n)
      ASSERT_EQ(crc32c(buf.data() + start, n), reference(buf.data() + start, n)) << start << " " << n;
  const uint32_t whole = crc32c(buf.data(), buf.size());
  EXPECT_EQ(whole, reference(buf.data(), buf.size()));
  for (size_t split = 0; split <= buf.size(); ++split)
    ASSERT_EQ(crc32c_extend(crc32c(buf.data(), split), buf.data() + split, buf.size() - split), whole) << split;
}

}  // namespace
}  // namespace synet
