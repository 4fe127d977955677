// A recording of what one vehicle receives in the host SIL and the force commands it sent,
// written by sim_host/tools/record_replay (tests/target/replay/paper_replay_<scalar>.bin) and
// compiled into the image as a byte array at build time (bin_to_cpp.cmake).
//
// Layout (little endian): "AUVREC1" NUL, u32 steps, u32 frames_size, 112-byte NUL-terminated
// description; steps x 5 binary64 force commands (N, N m); the received frames in the format
// of hal/baremetal/replay_bus.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace auv::replay {

extern const std::uint8_t kRecording[];
extern const std::size_t kRecordingSize;

inline constexpr std::size_t kHeaderSize = 128;
inline constexpr std::size_t kDescriptionSize = 112;
inline constexpr char kMagic[8] = {'A', 'U', 'V', 'R', 'E', 'C', '1', '\0'};

struct Recording {
  const std::uint8_t* frames = nullptr;
  std::size_t frames_size = 0;
  std::size_t steps = 0;
  const std::uint8_t* tau = nullptr;
  const char* description = "";
};

inline std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

// False if the data is not a whole recording of this layout.
inline bool open_recording(const std::uint8_t* data, std::size_t size, Recording* out) {
  if (size < kHeaderSize || std::memcmp(data, kMagic, sizeof kMagic) != 0) return false;
  const std::size_t steps = read_u32(data + 8);
  const std::size_t frames = read_u32(data + 12);
  if (data[16 + kDescriptionSize - 1] != 0) return false;
  if (steps > (size - kHeaderSize) / 40 || frames != size - kHeaderSize - 40 * steps) return false;
  out->steps = steps;
  out->frames_size = frames;
  out->tau = data + kHeaderSize;
  out->frames = data + kHeaderSize + 40 * steps;
  out->description = reinterpret_cast<const char*>(data + 16);
  return true;
}

// The recorded command of step k, axis a (the host's binary64 value).
inline double expected_tau(const Recording& r, std::size_t k, int a) {
  double v;
  std::memcpy(&v, r.tau + 40 * k + 8 * static_cast<std::size_t>(a), sizeof v);
  return v;
}

}  // namespace auv::replay
