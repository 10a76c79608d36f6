// Header corruption, truncation and byte flips: the loader must return an
// error naming the problem, never crash or accept garbage silently.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "deploy_test_util.h"

namespace synet {
namespace {

using namespace deploy_test;  // NOLINT
namespace df = deploy;

class DeployCorruption : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = serialize_or_die(make_sample_graph());
    ASSERT_FALSE(good_.empty());
  }
  // Patches a header field, re-checksums so the field's own check is what fires.
  template <class T>
  Status with_field(size_t at, T v) {
    std::vector<std::byte> b = good_;
    poke<T>(b, at, v);
    fix_checksum(b);
    return parse_status(b);
  }
  std::vector<std::byte> good_;
};

#define EXPECT_ERROR_MENTIONS(status, text)                                             \
  do {                                                                                  \
    const Status st_ = (status);                                                        \
    EXPECT_FALSE(st_.ok()) << "expected an error mentioning \"" << (text) << "\"";      \
    EXPECT_NE(st_.message().find(text), std::string::npos) << st_.message();            \
  } while (0)

TEST_F(DeployCorruption, Magic) {
  for (size_t i = 0; i < 8; ++i) EXPECT_ERROR_MENTIONS(with_field<uint8_t>(i, 'x'), "magic");
}

TEST_F(DeployCorruption, MajorVersionIsRejectedWithBothVersions) {
  const Status st = with_field<uint16_t>(df::kOffMajor, 2);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
  EXPECT_ERROR_MENTIONS(st, "version 2.0");
  EXPECT_ERROR_MENTIONS(st, "reads version 1.x");
  EXPECT_ERROR_MENTIONS(with_field<uint16_t>(df::kOffMajor, 0), "version 0.0");
}

TEST_F(DeployCorruption, NewerMinorVersionIsAccepted) {
  EXPECT_TRUE(with_field<uint16_t>(df::kOffMinor, 9).ok());
}

TEST_F(DeployCorruption, HeaderSize) {
  EXPECT_ERROR_MENTIONS(with_field<uint32_t>(df::kOffHeaderSize, 64), "header size field is 64");
  EXPECT_ERROR_MENTIONS(with_field<uint32_t>(df::kOffHeaderSize, 0xFFFFFFFFu), "header size field is 4294967295");
  // A larger header is legal (later minors) but then sections must start after it.
  EXPECT_ERROR_MENTIONS(with_field<uint32_t>(df::kOffHeaderSize, 256), "tensors section");
}

TEST_F(DeployCorruption, DeclaredFileSize) {
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(df::kOffFileSize, good_.size() + 1), "declares a file size");
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(df::kOffFileSize, 0), "declares a file size of 0");
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(df::kOffFileSize, std::numeric_limits<uint64_t>::max()),
                        "declares a file size");
}

TEST_F(DeployCorruption, Checksum) {
  std::vector<std::byte> b = good_;
  poke<uint32_t>(b, df::kOffChecksum, peek<uint32_t>(b, df::kOffChecksum) ^ 1u);
  EXPECT_ERROR_MENTIONS(parse_status(b), "checksum mismatch");
  EXPECT_TRUE(parse_status(b, /*verify_checksum=*/false).ok());
}

TEST_F(DeployCorruption, FlagsAndReservedHeaderBytes) {
  EXPECT_ERROR_MENTIONS(with_field<uint32_t>(df::kOffFlags, 4), "flags");
  EXPECT_ERROR_MENTIONS(with_field<uint8_t>(df::kHeaderSize - 1, 1), "reserved header byte 127");
}

TEST_F(DeployCorruption, SectionTableEntries) {
  const uint64_t kMax = std::numeric_limits<uint64_t>::max();
  const uint64_t size = good_.size();
  for (size_t s = 0; s < df::kSectionCount; ++s) {
    const std::string name = df::kSectionNames[s];
    SCOPED_TRACE(name);
    const size_t at = df::section_entry_offset(static_cast<df::Section>(s));
    for (uint64_t off : {uint64_t{0}, uint64_t{64}, size + 1, size + 64, kMax, kMax - 63, kMax - 7})
      EXPECT_ERROR_MENTIONS(with_field<uint64_t>(at, off), name + " section");
    for (uint64_t sz : {size, size + 1, kMax, kMax - 127, uint64_t{1} << 63})
      EXPECT_ERROR_MENTIONS(with_field<uint64_t>(at + 8, sz), name + " section");
  }
  const size_t data_at = df::section_entry_offset(df::Section::kData);
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(data_at, peek<uint64_t>(good_, data_at) - 8), "not a multiple of 64");
  // Nodes claims to start inside the tensors section.
  const size_t nodes_at = df::section_entry_offset(df::Section::kNodes);
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(nodes_at, section_offset(good_, df::Section::kTensors) + 8), "overlaps");
}

TEST_F(DeployCorruption, SectionSizesMustMatchTheirContents) {
  // One byte less: the last record is cut short; the loader reports the section.
  const size_t meta_at = df::section_entry_offset(df::Section::kMetadata);
  EXPECT_ERROR_MENTIONS(with_field<uint64_t>(meta_at + 8, peek<uint64_t>(good_, meta_at + 8) - 1), "metadata section");
  // Fewer tensors than records: the rest is unparsed.
  std::vector<std::byte> b = good_;
  const size_t tcount = section_offset(b, df::Section::kTensors);
  poke<uint32_t>(b, tcount, peek<uint32_t>(b, tcount) - 1);
  fix_checksum(b);
  EXPECT_ERROR_MENTIONS(parse_status(b), "unparsed bytes");
}

TEST_F(DeployCorruption, TruncatedAtEveryLength) {
  for (size_t len = 0; len < good_.size(); ++len) {
    std::vector<std::byte> b(good_.begin(), good_.begin() + static_cast<std::ptrdiff_t>(len));
    ASSERT_FALSE(parse_status(b, true).ok()) << len;
    ASSERT_FALSE(parse_status(b, false).ok()) << len;
    if (len >= df::kHeaderSize) {
      // Even when the header is made to agree with the cut, the sections do not.
      poke<uint64_t>(b, df::kOffFileSize, len);
      fix_checksum(b);
      const Status st = parse_status(b);
      ASSERT_FALSE(st.ok()) << len;
      ASSERT_NE(st.message().find("section"), std::string::npos) << len << ": " << st.message();
    } else if (len >= 8) {
      ASSERT_NE(parse_status(b).message().find("smaller than the 128-byte"), std::string::npos) << len;
    }
  }
}

TEST_F(DeployCorruption, SingleByteFlipsAnywhere) {
  size_t accepted_without_checksum = 0;
  for (size_t i = 0; i < good_.size(); ++i) {
    for (uint8_t mask : {uint8_t{0x01}, uint8_t{0x80}, uint8_t{0xFF}}) {
      std::vector<std::byte> b = good_;
      b[i] ^= std::byte{mask};
      const Status with_crc = parse_status(b, true);
      ASSERT_FALSE(with_crc.ok()) << "flip at " << i;
      if (i >= df::kOffChecksum) {
        ASSERT_NE(with_crc.message().find("checksum"), std::string::npos) << i << ": " << with_crc.message();
      }
      // Without the checksum the flip may land in weights or a name and stay
      // valid; what matters is a clean answer either way (ASan checks the rest).
      AlignedFile f(b);
      ParseOptions opt;
      opt.verify_checksum = false;
      auto g = parse_deploy_file(f.bytes(), opt);
      if (g.ok()) {
        ++accepted_without_checksum;
        ASSERT_TRUE(validate_graph_structure(*g).ok());
        for (const TensorInfo& t : g->tensors) {
          if (!t.is_constant()) continue;
          ASSERT_GE(t.data, f.bytes().data());
          ASSERT_LE(t.data + t.nbytes(), f.bytes().data() + f.bytes().size());
        }
      } else {
        ASSERT_FALSE(g.status().message().empty());
      }
    }
  }
  EXPECT_GT(accepted_without_checksum, 0u);  // flips inside weight bytes
}

}  // namespace
}  // namespace synet
