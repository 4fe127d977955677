// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor): the transfer CRC
// of Cyphal/CAN and DroneCAN multi-frame transfers. Check value of "123456789" is 0x29B1.
#pragma once

#include <cstddef>
#include <cstdint>

namespace auv::can {

inline constexpr std::uint16_t kCrc16Init = 0xFFFF;

inline constexpr std::uint16_t crc16_add(std::uint16_t crc, std::uint8_t byte) {
  crc = static_cast<std::uint16_t>(crc ^ static_cast<std::uint16_t>(byte << 8));
  for (int b = 0; b < 8; ++b) {
    crc = (crc & 0x8000u) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021u)
                          : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

inline constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n,
                                     std::uint16_t crc = kCrc16Init) {
  for (std::size_t i = 0; i < n; ++i) crc = crc16_add(crc, data[i]);
  return crc;
}

}  // namespace auv::can
