// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor): the transfer CRC
// of Cyphal/CAN and DroneCAN multi-frame transfers. Check value of "123456789" is 0x29B1.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace auv::can {

inline constexpr std::uint16_t kCrc16Init = 0xFFFF;

// The register after shifting the byte b through it bit by bit (the polynomial division of
// b x^16), the classic table: one lookup per byte instead of eight conditional shifts (a
// broadcast plan is ~250 bytes per control step; 512 B of flash).
constexpr std::uint16_t crc16_bitwise(std::uint16_t crc) {
  for (int b = 0; b < 8; ++b) {
    crc = (crc & 0x8000u) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021u)
                          : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

constexpr std::array<std::uint16_t, 256> crc16_table() {
  std::array<std::uint16_t, 256> t{};
  for (std::size_t b = 0; b < 256; ++b) t[b] = crc16_bitwise(static_cast<std::uint16_t>(b << 8));
  return t;
}

inline constexpr std::array<std::uint16_t, 256> kCrc16Table = crc16_table();

inline constexpr std::uint16_t crc16_add(std::uint16_t crc, std::uint8_t byte) {
  return static_cast<std::uint16_t>((crc << 8) ^ kCrc16Table[(crc >> 8) ^ byte]);
}

inline constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n,
                                     std::uint16_t crc = kCrc16Init) {
  for (std::size_t i = 0; i < n; ++i) crc = crc16_add(crc, data[i]);
  return crc;
}

}  // namespace auv::can
