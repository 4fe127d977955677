// Clock interface of the HAL: a backend provides `std::uint64_t now_us() const` (monotonic,
// microseconds). LockstepClock is the one the simulator owns: time moves only when the SIL
// says so (a TimeSync frame), which makes multi-process runs deterministic.
#pragma once

#include <cstdint>

namespace auv::hal {

class LockstepClock {
 public:
  std::uint64_t now_us() const { return now_; }
  // Time never runs backwards: an older value is ignored.
  void advance_to(std::uint64_t t_us) {
    if (t_us > now_) now_ = t_us;
  }

 private:
  std::uint64_t now_ = 0;
};

}  // namespace auv::hal
