// Cycle-accurate clock of a Cortex-M7 board: the DWT cycle counter (CYCCNT), extended to 64
// bits in software. now_us() (the HAL clock interface) and cycles() feed the vehicle program's
// perf counters and the per-step cycle report. The 32-bit counter wraps every 2^32 / f_core
// (8.9 s at 480 MHz); reading it at least once per wrap (every control step) keeps the
// extension right.
//
// Only on hardware: qemu does not model the DWT (CYCCNT reads as zero there, and start()
// reports the counter absent). This path is compiled and linked into the image but has not
// run on a board.
#pragma once

#include <cstdint>

namespace auv::hal {

class DwtCycleClock {
 public:
  explicit DwtCycleClock(std::uint32_t core_hz) : core_hz_(core_hz) {}

  // Enables trace (DEMCR.TRCENA) and the cycle counter; false if the core has none
  // (DWT_CTRL.NOCYCCNT) or it does not count.
  bool start() {
    reg(kDemcr) = reg(kDemcr) | (1u << 24);
    if ((reg(kDwtCtrl) & (1u << 25)) != 0) return false;
    reg(kDwtCyccnt) = 0;
    reg(kDwtCtrl) = reg(kDwtCtrl) | 1u;
    const std::uint32_t a = reg(kDwtCyccnt);
    for (volatile int k = 0; k < 16; k = k + 1) {
    }
    present_ = reg(kDwtCyccnt) != a;
    return present_;
  }
  bool present() const { return present_; }

  std::uint64_t cycles() const {
    const std::uint32_t c = reg(kDwtCyccnt);
    if (c < last_) high_ += 1ull << 32;
    last_ = c;
    return high_ | c;
  }
  std::uint64_t now_us() const { return cycles() / (core_hz_ / 1000000u); }

 private:
  static constexpr std::uintptr_t kDemcr = 0xE000EDFCu;
  static constexpr std::uintptr_t kDwtCtrl = 0xE0001000u;
  static constexpr std::uintptr_t kDwtCyccnt = 0xE0001004u;
  static volatile std::uint32_t& reg(std::uintptr_t a) {
    return *reinterpret_cast<volatile std::uint32_t*>(a);
  }

  std::uint32_t core_hz_;
  bool present_ = false;
  mutable std::uint32_t last_ = 0;
  mutable std::uint64_t high_ = 0;
};

}  // namespace auv::hal
