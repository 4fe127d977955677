// One CAN or CAN FD frame as every HAL backend delivers it and the protocol codes it. The HAL
// owns the type (the bus driver is the one that fills it); plain data, fixed size.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace auv::can {

inline constexpr std::size_t kClassicMaxLen = 8;
inline constexpr std::size_t kFdMaxLen = 64;

// Frame format used for transmission: CAN FD (64-byte frames) by default, classic CAN also works.
enum class FrameMode : std::uint8_t { kFd = 0, kClassic = 1 };

inline constexpr std::size_t max_frame_len(FrameMode m) {
  return m == FrameMode::kFd ? kFdMaxLen : kClassicMaxLen;
}

struct CanFrame {
  std::uint32_t id = 0;        // 11-bit standard identifier (extended ids are not used)
  bool extended = false;       // 29-bit identifier flag: such frames are not ours and are dropped
  bool fd = false;             // CAN FD frame (else classic)
  bool brs = false;            // FD bit-rate switch requested
  std::uint8_t len = 0;        // data bytes, a valid (FD) DLC length
  std::uint64_t stamp_us = 0;  // receive time (kernel timestamp where the backend has one)
  std::array<std::uint8_t, kFdMaxLen> data{};
};

// Valid CAN FD data lengths are 0..8, 12, 16, 20, 24, 32, 48, 64.
inline constexpr bool valid_fd_length(std::size_t n) {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

// Smallest valid FD length >= n (n <= 64).
inline constexpr std::size_t round_up_fd_length(std::size_t n) {
  if (n <= 8) return n;
  if (n <= 12) return 12;
  if (n <= 16) return 16;
  if (n <= 20) return 20;
  if (n <= 24) return 24;
  if (n <= 32) return 32;
  if (n <= 48) return 48;
  return 64;
}

}  // namespace auv::can
