// Elapsed-time counter of one stage of the periodic step (PX4-style perf): min, max, mean and
// the number of samples, in microseconds. Fixed size, no heap.
#pragma once

#include <cstdint>

#include "firmware/msg/vehicle_messages.hpp"

namespace auv {

struct PerfCounter {
  std::uint64_t count = 0;
  std::uint64_t sum_us = 0;
  std::uint32_t min_us = 0;
  std::uint32_t max_us = 0;

  void add(std::uint64_t us) {
    const auto v = static_cast<std::uint32_t>(us > 0xFFFFFFFFull ? 0xFFFFFFFFull : us);
    if (count == 0 || v < min_us) min_us = v;
    if (v > max_us) max_us = v;
    sum_us += v;
    ++count;
  }
  std::uint32_t mean_us() const {
    return count == 0 ? 0 : static_cast<std::uint32_t>(sum_us / count);
  }
  StageTiming timing() const { return StageTiming{min_us, max_us, mean_us()}; }
};

}  // namespace auv
