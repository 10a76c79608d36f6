// CRC-8 SAE J1850: the check value, the AUTOSAR "Specification of CRC
// Routines" test vectors, the table against the bit-wise definition, and the
// message CRC vectors that docs/can-protocol.md lists.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "sbp_crc8.h"

namespace {

uint8_t crc8_bitwise(const std::vector<uint8_t>& d) {
  uint8_t reg = 0xFF;
  for (uint8_t b : d) {
    reg ^= b;
    for (int i = 0; i < 8; ++i) reg = (reg & 0x80) ? static_cast<uint8_t>((reg << 1) ^ 0x1D) : static_cast<uint8_t>(reg << 1);
  }
  return static_cast<uint8_t>(reg ^ 0xFF);
}

uint8_t crc(const std::vector<uint8_t>& d) { return sbp_crc8(d.data(), d.size()); }

TEST(Crc8, CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(sbp_crc8(reinterpret_cast<const uint8_t*>(s), std::strlen(s)), 0x4B);
}

TEST(Crc8, AutosarVectors) {
  EXPECT_EQ(crc({0x00, 0x00, 0x00, 0x00}), 0x59);
  EXPECT_EQ(crc({0xF2, 0x01, 0x83}), 0x37);
  EXPECT_EQ(crc({0x0F, 0xAA, 0x00, 0x55}), 0x79);
  EXPECT_EQ(crc({0x00, 0xFF, 0x55, 0x11}), 0xB8);
  EXPECT_EQ(crc({0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}), 0xCB);
  EXPECT_EQ(crc({0x92, 0x6B, 0x55}), 0x8C);
  EXPECT_EQ(crc({0xFF, 0xFF, 0xFF, 0xFF}), 0x74);
  EXPECT_EQ(crc({}), 0x00);
}

TEST(Crc8, TableMatchesBitwiseDefinition) {
  std::vector<uint8_t> d;
  for (int i = 0; i < 300; ++i) {
    d.push_back(static_cast<uint8_t>(i * 37 + 11));
    ASSERT_EQ(crc(d), crc8_bitwise(d)) << "length " << d.size();
  }
  for (int b = 0; b < 256; ++b) ASSERT_EQ(crc({static_cast<uint8_t>(b)}), crc8_bitwise({static_cast<uint8_t>(b)}));
}

TEST(Crc8, UpdateIsIncremental) {
  const std::vector<uint8_t> d = {1, 2, 3, 4, 5, 6, 7};
  uint8_t reg = sbp_crc8_update(SBP_CRC8_INIT, d.data(), 3);
  reg = sbp_crc8_update(reg, d.data() + 3, 4);
  EXPECT_EQ(static_cast<uint8_t>(reg ^ SBP_CRC8_XOROUT), crc(d));
}

// Message CRC = CRC over (id low, id high, bytes 1..n-1): docs/can-protocol.md.
struct Vector {
  uint32_t id;
  std::vector<uint8_t> frame;  // as on the wire, CRC in byte 0
};

TEST(Crc8, MessageVectorsFromTheProtocolDoc) {
  const Vector vs[] = {
      {0x080, {0x3C, 0x00, 0x00, 0x00, 0x2A, 0x00, 0xFF, 0x00}},
      {0x080, {0xE6, 0x01, 0x01, 0x01, 0x2B, 0x00, 0x0C, 0x00}},
      {0x100, {0xF9, 0x05, 0x01, 0x00, 0x2A, 0x0C, 0x00, 0x07}},
      {0x100, {0x1C, 0x06, 0x93, 0x08, 0x2B, 0xFF, 0x03, 0x07}},
      {0x200, {0x72, 0x00, 0x03, 0x10, 0x10, 0x04, 0x2A, 0x00}},
      {0x201, {0x07, 0x00, 0x03, 0x00, 0x10, 0x32, 0x54, 0x76}},
  };
  for (const Vector& v : vs) {
    EXPECT_EQ(sbp_message_crc(v.id, v.frame.data(), v.frame.size()), v.frame[0]) << std::hex << v.id;
    std::vector<uint8_t> id_and_body = {static_cast<uint8_t>(v.id & 0xFF), static_cast<uint8_t>(v.id >> 8)};
    id_and_body.insert(id_and_body.end(), v.frame.begin() + 1, v.frame.end());
    EXPECT_EQ(crc8_bitwise(id_and_body), v.frame[0]);
  }
  std::vector<uint8_t> fd(64, 0xFF);
  fd[0] = 0;
  fd[1] = 0;
  fd[2] = 3;
  fd[3] = 0;
  EXPECT_EQ(sbp_message_crc(0x202, fd.data(), fd.size()), 0x9A);
}

TEST(Crc8, DataIdIsCovered) {
  std::vector<uint8_t> f = {0, 0x05, 0x01, 0x00, 0x2A, 0x0C, 0x00, 0x07};
  sbp_seal(0x100, f.data(), f.size(), 5);
  EXPECT_EQ(f[0], 0xF9);
  EXPECT_NE(sbp_message_crc(0x101, f.data(), f.size()), f[0]);  // same bytes, other identifier
  EXPECT_NE(sbp_message_crc(0x080, f.data(), f.size()), f[0]);
}

TEST(Crc8, EverySingleBitFlipIsDetected) {
  std::vector<uint8_t> f = {0, 0x05, 0x01, 0x00, 0x2A, 0x0C, 0x00, 0x07};
  sbp_seal(0x100, f.data(), f.size(), 5);
  for (size_t byte = 0; byte < f.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> g = f;
      g[byte] ^= static_cast<uint8_t>(1u << bit);
      EXPECT_NE(sbp_message_crc(0x100, g.data(), g.size()), g[0]) << byte << ":" << bit;
    }
}

}  // namespace
