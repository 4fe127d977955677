// libFuzzer target: arbitrary byte strings cut into CAN frames, fed to the protocol decoder.
// Finds reads past a frame, trusted length fields and crashes (with ASan/UBSan). Built by
// CMake with -DAUV_BUILD_FUZZ=ON (tests/fuzz/CMakeLists.txt); run by tests/fuzz/run.sh.
// Input format: per frame 1 byte id selector, 1 byte flags/length, then that many data bytes.
#include <cstddef>
#include <cstdint>

#include "firmware/protocol/bus_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auv::can::Decoder decoder;
  static std::uint64_t now = 0;
  auv::can::Decoded m;
  std::size_t p = 0;
  while (p + 2 <= size) {
    auv::can::CanFrame f;
    // Bias ids towards ours: base ids of the catalogue plus a vehicle nibble.
    static const std::uint16_t bases[] = {0x010, 0x018, 0x020, 0x030, 0x100,
                                          0x110, 0x120, 0x140, 0x200, 0x7FF};
    f.id = bases[data[p] % 10] | (data[p] >> 4);
    f.fd = (data[p + 1] & 0x80) != 0;
    f.extended = (data[p + 1] & 0x40) == 0x40 && (data[p] & 1);
    f.len = static_cast<std::uint8_t>(data[p + 1] & 0x7F);  // may be invalid on purpose
    p += 2;
    const std::size_t n = f.len < 64 ? f.len : 64;
    for (std::size_t k = 0; k < n && p < size; ++k) f.data[k] = data[p++];
    now += 1000;
    decoder.accept(f, now, &m);
  }
  return 0;
}
