// CAN bus interface of the HAL. A backend is a class chosen at configure/compile time (the
// firmware application is a template over it), never a virtual interface inside the core:
//
//   SendResult send(const can::CanFrame& f, std::uint64_t deadline_us);
//       queue f for transmission; wait at most until deadline_us (the backend's monotonic
//       clock, microseconds; 0 = do not wait). kTimeout: the TX queue stayed full.
//   RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us);
//       next received frame with its receive time in f->stamp_us (the kernel's timestamp
//       where there is one); kTimeout if none before the deadline.
//   bool set_filters(const CanFilter* filters, std::size_t n);   // n = 0: receive everything
//   BusStats stats() const;
//
// Backends: hal/mem/mem_bus.hpp (in-memory, tests and in-process SIL), hal/linux/
// socketcan_bus.hpp (Linux SocketCAN), hal/linux/hub_bus.hpp (userspace bus between processes
// for kernels without CAN), hal/baremetal/stub_bus.hpp (Cortex-M build until a driver exists).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_frame.hpp"

namespace auv::hal {

enum class SendResult : std::uint8_t { kSent, kTimeout, kError };
enum class RecvResult : std::uint8_t { kFrame, kTimeout, kError };

constexpr const char* to_string(SendResult r) {
  return r == SendResult::kSent ? "sent" : (r == SendResult::kTimeout ? "timeout" : "error");
}

// Acceptance filter: a frame passes if (frame.id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

inline bool passes(const CanFilter* filters, std::size_t n, std::uint32_t id) {
  if (n == 0) return true;
  for (std::size_t k = 0; k < n; ++k) {
    if ((id & filters[k].mask) == (filters[k].id & filters[k].mask)) return true;
  }
  return false;
}

struct BusStats {
  std::uint64_t tx = 0;
  std::uint64_t rx = 0;
  std::uint64_t tx_timeout = 0;
  std::uint64_t tx_error = 0;
  std::uint64_t rx_error = 0;
  std::uint64_t rx_overflow = 0;  // frames the receive queue dropped (SO_RXQ_OVFL on Linux)
};

}  // namespace auv::hal
