// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78): the deploy file's
// whole-file checksum. Portable table-driven slicing-by-8, no CPU intrinsics,
// so a file checksummed on the workstation verifies on any board.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace synet {

// Continues a CRC over more bytes: crc32c_extend(crc32c(a), b) == crc32c(a ++ b).
// Start with crc = 0.
uint32_t crc32c_extend(uint32_t crc, const void* data, size_t size);

inline uint32_t crc32c(const void* data, size_t size) { return crc32c_extend(0, data, size); }
inline uint32_t crc32c(std::span<const std::byte> bytes) { return crc32c(bytes.data(), bytes.size()); }

}  // namespace synet
