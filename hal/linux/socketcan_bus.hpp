// Linux SocketCAN backend: CAN_RAW socket with CAN FD frames enabled (CAN_RAW_FD_FRAMES; the
// frame kind on receive is taken from the read size), kernel acceptance filters
// (CAN_RAW_FILTER), kernel receive timestamps (SO_TIMESTAMP, CLOCK_REALTIME) and the socket's
// drop counter (SO_RXQ_OVFL). Deadlines are CLOCK_MONOTONIC microseconds.
//
// The receive queue is sized for bursts: a socket queue that is full drops frames (counted in
// stats().rx_overflow), and a lost frame loses its whole multi-frame transfer. The kernel's
// default (net.core.rmem_default, 208 KiB) holds about 270 CAN frames, fewer than one control
// period of a 4-vehicle classic-CAN fleet; kReceiveBufferBytes holds one period of what a
// vehicle accepts in a 16-vehicle classic-CAN fleet (about 1100 frames, docs/protocol.md
// "Bus load") at the kernel's ~770 bytes of accounting per frame, with room to spare.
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

  static constexpr std::size_t kReceiveBufferBytes = 2u << 20;
  // The receive buffer the kernel granted (SO_RCVBUF as reported, bytes): kReceiveBufferBytes
  // with CAP_NET_ADMIN or a large enough net.core.rmem_max, else 2 x rmem_max.
  std::size_t receive_buffer_bytes() const { return receive_buffer_bytes_; }

 private:
  void size_receive_queue();
  std::size_t receive_buffer_bytes_ = 0;
  bool fd_frames_ = true;
  std::uint32_t last_ovfl_ = 0;
};

}  // namespace auv::hal
