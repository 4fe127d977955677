// Linux clock and log backends (host only).
#pragma once

#include <time.h>

#include <cstdint>
#include <cstdio>

#include "hal/log.hpp"

namespace auv::hal {

inline std::uint64_t timespec_us(const timespec& ts) {
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000ull;
}

// CLOCK_MONOTONIC in microseconds.
class MonotonicClock {
 public:
  std::uint64_t now_us() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return timespec_us(ts);
  }
};

// CLOCK_REALTIME in microseconds (the base of SO_TIMESTAMP and of candump logs).
inline std::uint64_t realtime_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return timespec_us(ts);
}

struct StderrLog {
  const char* tag = "auv";
  void write(LogLevel level, const char* line) {
    std::fprintf(stderr, "%s: %s: %s\n", tag, level_name(level), line);
  }
};

}  // namespace auv::hal
