// Worst-case time one CAN frame occupies the bus (ISO 11898-1 frame layout, 11-bit
// identifier, data frame, with the 3-bit intermission), in seconds.
//   Classic CAN, n data bytes: 47 + 8n bits, of which 34 + 8n (SOF to the end of the CRC) are
//   bit-stuffed; at worst one stuff bit per 4 bits after the first: floor((34 + 8n - 1) / 4).
//   CAN FD (FDF = 1, BRS = 1): SOF..BRS (17 bits) and CRC delimiter, ACK, ACK delimiter, EOF
//   and intermission (13 bits) at the nominal rate; ESI, DLC, data, stuff count (4), CRC (17
//   bits up to 16 data bytes, 21 above) and its fixed stuff bits (1 + (4 + CRC) / 4) at the
//   data rate. Dynamic stuffing (SOF to the end of the data) at worst floor((22 + 8n - 1) / 4)
//   bits, the 4 that can fall in the arbitration phase counted at the nominal rate.
#pragma once

#include <cstddef>

namespace auv::tools {

inline constexpr std::size_t classic_frame_bits(std::size_t n) {
  return 47 + 8 * n + (34 + 8 * n - 1) / 4;
}

struct FdFrameBits {
  std::size_t nominal = 0;  // bits at the nominal (arbitration) rate
  std::size_t data = 0;     // bits at the data rate
};

inline constexpr FdFrameBits fd_frame_bits(std::size_t n) {
  const std::size_t crc = n <= 16 ? 17 : 21;
  const std::size_t fixed_stuff = 1 + (4 + crc) / 4;
  const std::size_t dynamic_stuff = (22 + 8 * n - 1) / 4;
  const std::size_t arbitration_stuff = 4;  // floor((17 - 1) / 4): SOF..BRS
  FdFrameBits b;
  b.nominal = 17 + arbitration_stuff + 13;
  b.data = 5 + 8 * n + 4 + crc + fixed_stuff + (dynamic_stuff - arbitration_stuff);
  return b;
}

inline double classic_frame_seconds(std::size_t n, double bitrate) {
  return static_cast<double>(classic_frame_bits(n)) / bitrate;
}

inline double fd_frame_seconds(std::size_t n, double nominal_bitrate, double data_bitrate) {
  const FdFrameBits b = fd_frame_bits(n);
  return static_cast<double>(b.nominal) / nominal_bitrate +
         static_cast<double>(b.data) / data_bitrate;
}

// Classic CAN 8 bytes: 135 bits worst case (the textbook figure).
static_assert(classic_frame_bits(8) == 135, "classic CAN worst case: 135 bits for 8 bytes");
static_assert(classic_frame_bits(0) == 55, "classic CAN worst case: 55 bits for 0 bytes");

}  // namespace auv::tools
