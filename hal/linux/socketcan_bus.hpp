// Linux SocketCAN backend: CAN_RAW socket with CAN FD frames enabled (CAN_RAW_FD_FRAMES; the
// frame kind on receive is taken from the read size), kernel acceptance filters
// (CAN_RAW_FILTER), kernel receive timestamps (SO_TIMESTAMP, CLOCK_REALTIME) and the socket's
// drop counter (SO_RXQ_OVFL). Deadlines are CLOCK_MONOTONIC microseconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"
#include "hal/linux/socket_io.hpp"

namespace auv::hal {

class SocketCanBus : public SocketBackend {
 public:
  // Opens and binds to the interface. On failure returns false and error() says why
  // (e.g. "socket(PF_CAN): Address family not supported by protocol" on kernels without CAN).
  bool open(const std::string& ifname, bool fd_frames = true);

  SendResult send(const can::CanFrame& f, std::uint64_t deadline_us);
  RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us);
  bool set_filters(const CanFilter* filters, std::size_t n);

 private:
  bool fd_frames_ = true;
  std::uint32_t last_ovfl_ = 0;
};

}  // namespace auv::hal
