// One CAN or CAN FD frame, independent of any CAN stack (no <linux/can.h>
// in the public headers, so the encoder builds for targets without one).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace synet::can {

// Identifier flag bits, the same values SocketCAN uses in can_id.
inline constexpr uint32_t kCanEffFlag = 0x80000000u;  // 29-bit extended identifier
inline constexpr uint32_t kCanRtrFlag = 0x40000000u;  // remote transmission request
inline constexpr uint32_t kCanErrFlag = 0x20000000u;  // error frame (from the controller)
inline constexpr uint32_t kCanSffMask = 0x000007FFu;
inline constexpr uint32_t kCanEffMask = 0x1FFFFFFFu;

// CAN FD flag bits, the same values as SocketCAN's canfd_frame.flags.
inline constexpr uint8_t kFdBrs = 0x01;  // bit-rate switch in the data phase
inline constexpr uint8_t kFdEsi = 0x02;  // error state indicator
inline constexpr uint8_t kFdFdf = 0x04;  // marks an FD frame (set by kernels >= 6 on receive)

inline constexpr size_t kClassicMaxLen = 8;
inline constexpr size_t kFdMaxLen = 64;

struct CanFrame {
  uint32_t id = 0;       // identifier plus the flag bits above
  uint8_t len = 0;       // payload bytes
  bool fd = false;       // a CAN FD frame (len may then be 0..8, 12, 16, 20, 24, 32, 48, 64)
  uint8_t fd_flags = 0;  // kFdBrs | kFdEsi | kFdFdf, FD frames only
  std::array<uint8_t, kFdMaxLen> data{};

  std::span<const uint8_t> payload() const { return {data.data(), len}; }
  bool operator==(const CanFrame& o) const {
    return id == o.id && len == o.len && fd == o.fd && fd_flags == o.fd_flags &&
           std::equal(data.begin(), data.begin() + len, o.data.begin());
  }
};

// True for the lengths a frame of that kind can have on the wire.
constexpr bool valid_can_length(size_t len, bool fd) {
  if (!fd) return len <= kClassicMaxLen;
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

}  // namespace synet::can
