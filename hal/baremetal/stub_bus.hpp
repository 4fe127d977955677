// Bare-metal placeholder backends for the Cortex-M build: they compile and link without an OS
// and make the firmware's behaviour explicit until a real FDCAN driver exists: nothing is
// ever received, every send reports kError (counted), time comes from a tick the board's
// SysTick handler advances.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_bus.hpp"

namespace auv::hal {

class StubCanBus {
 public:
  SendResult send(const can::CanFrame&, std::uint64_t) {
    ++stats_.tx_error;
    return SendResult::kError;
  }
  RecvResult receive(can::CanFrame*, std::uint64_t) { return RecvResult::kTimeout; }
  bool set_filters(const CanFilter*, std::size_t) { return true; }
  BusStats stats() const { return stats_; }

 private:
  BusStats stats_{};
};

class TickClock {
 public:
  std::uint64_t now_us() const { return ticks_ * period_us_; }
  void tick() { ++ticks_; }
  void set_period_us(std::uint64_t p) { period_us_ = p; }

 private:
  std::uint64_t ticks_ = 0;
  std::uint64_t period_us_ = 1000;
};

}  // namespace auv::hal
