// Linux SocketCAN backend: CAN_RAW socket with CAN FD frames enabled (CAN_RAW_FD_FRAMES; the
// frame kind on receive is taken from the read size), kernel acceptance filters
// (CAN_RAW_FILTER), kernel receive timestamps (SO_TIMESTAMP, CLOCK_REALTIME) and the socket's
// drop counter (SO_RXQ_OVFL). Deadlines are CLOCK_MONOTONIC microseconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"

namespace auv::hal {

class SocketCanBus {
 public:
  SocketCanBus() = default;
  ~SocketCanBus();
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  // Opens and binds to the interface. On failure returns false and error() says why
  // (e.g. "socket(PF_CAN): Address family not supported by protocol" on kernels without CAN).
  bool open(const std::string& ifname, bool fd_frames = true);
  void close();
  const std::string& error() const { return error_; }

  SendResult send(const can::CanFrame& f, std::uint64_t deadline_us);
  RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us);
  bool set_filters(const CanFilter* filters, std::size_t n);
  BusStats stats() const { return stats_; }
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  bool fd_frames_ = true;
  std::uint32_t last_ovfl_ = 0;
  BusStats stats_{};
  std::string error_;
};

}  // namespace auv::hal
