// Host-side view of a CAN bus for the simulator process: a small virtual interface (host code
// may use dynamic dispatch) over the HAL backends, so one simulator binary can run on
// SocketCAN, the userspace hub or the in-memory bus, chosen on the command line.
#pragma once

#include <memory>
#include <string>

#include "hal/can_bus.hpp"

namespace auv::sim {

class HostBus {
 public:
  virtual ~HostBus() = default;
  virtual hal::SendResult send(const can::CanFrame& f, std::uint64_t deadline_us) = 0;
  virtual hal::RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us) = 0;
  virtual hal::BusStats stats() const = 0;
};

template <class Backend>
class HostBusAdapter final : public HostBus {
 public:
  explicit HostBusAdapter(Backend& b) : b_(b) {}
  hal::SendResult send(const can::CanFrame& f, std::uint64_t deadline_us) override {
    return b_.send(f, deadline_us);
  }
  hal::RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us) override {
    return b_.receive(f, deadline_us);
  }
  hal::BusStats stats() const override { return b_.stats(); }

 private:
  Backend& b_;
};

// Opens "socketcan:IFACE" or "hub:NAME" (a bare name means socketcan). Throws
// std::runtime_error with the backend's reason on failure.
std::unique_ptr<HostBus> open_host_bus(const std::string& spec, bool fd_frames);

}  // namespace auv::sim
