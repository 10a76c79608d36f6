// On-disk layout of a .synet deploy file (see docs/deploy-format.md). Every
// multi-byte field is little-endian and is encoded and decoded byte by byte,
// so no host struct layout ever reaches the disk.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace synet::deploy {

// Constant tensor data is used in place (mmap), so its bytes must already be
// in host order; big-endian hosts would need a byte-swapping loader.
static_assert(std::endian::native == std::endian::little,
              "the .synet format stores weights little-endian and uses them in place");

inline constexpr std::array<char, 8> kMagic = {'S', 'Y', 'N', 'E', 'T', '-', 'R', 'T'};

// A reader accepts exactly its major version and any minor version of it:
// minor bumps only append header fields (growing header_size) or sections
// that an older reader may ignore. Anything else bumps the major.
inline constexpr uint16_t kMajorVersion = 1;
inline constexpr uint16_t kMinorVersion = 0;

// Tensor data, and the data section itself, start at multiples of this
// relative to the file start; a 64-byte aligned mapping keeps them aligned in
// memory for vector loads.
inline constexpr uint64_t kAlignment = 64;

// ---- header: fixed fields at fixed offsets ----
inline constexpr size_t kHeaderSize = 128;  // v1.0; header_size may be larger in later minors
inline constexpr size_t kOffMagic = 0;         // u8[8]
inline constexpr size_t kOffMajor = 8;         // u16
inline constexpr size_t kOffMinor = 10;        // u16
inline constexpr size_t kOffHeaderSize = 12;   // u32
inline constexpr size_t kOffFileSize = 16;     // u64, total bytes in the file
inline constexpr size_t kOffChecksum = 24;     // u32, CRC-32C of every other byte
inline constexpr size_t kOffFlags = 28;        // u32, must be 0 in v1
inline constexpr size_t kOffSections = 32;     // kSectionCount x {u64 offset, u64 size}
inline constexpr size_t kChecksumSize = 4;

enum class Section : uint8_t { kTensors = 0, kNodes, kGraphIO, kMetadata, kData };
inline constexpr size_t kSectionCount = 5;
inline constexpr const char* kSectionNames[kSectionCount] = {"tensors", "nodes", "graph io",
                                                             "metadata", "data"};
constexpr size_t section_entry_offset(Section s) { return kOffSections + 16 * static_cast<size_t>(s); }
static_assert(kOffSections + 16 * kSectionCount <= kHeaderSize);

// ---- records: smallest encoding of one element, to bound counts by the
// bytes actually left before anything is allocated ----
inline constexpr size_t kMinStringBytes = 4;                        // u32 length, no bytes
inline constexpr size_t kMinTensorBytes = kMinStringBytes + 4 + 16;  // name, dtype/kind/rank/pad, offset, size
inline constexpr size_t kMinNodeBytes = kMinStringBytes + 4 + 4 + 4 + 4;  // name, op+pad, 3 counts
inline constexpr size_t kMinAttrBytes = kMinStringBytes + 4 + 4;  // name, type+pad, smallest value
inline constexpr size_t kMinMetadataBytes = 2 * kMinStringBytes;

// ---- little-endian codecs ----
template <class T>
constexpr T load_le(const std::byte* p) {
  using U = std::make_unsigned_t<T>;
  U v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v = static_cast<U>(v | static_cast<U>(static_cast<U>(p[i]) << (8 * i)));
  return static_cast<T>(v);
}

template <class T>
constexpr void store_le(std::byte* p, T value) {
  using U = std::make_unsigned_t<T>;
  const U v = static_cast<U>(value);
  for (size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFFu);
}

}  // namespace synet::deploy
