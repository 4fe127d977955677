// The socket I/O the Linux bus backends share (SocketCAN and the userspace hub): one packet per
// call on a non-blocking descriptor, waiting with poll() until an absolute CLOCK_MONOTONIC
// deadline, and the kernel's receive time stamp (SO_TIMESTAMP, CLOCK_REALTIME) and receive-queue
// drop counter (SO_RXQ_OVFL) taken from the control messages of recvmsg().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"

namespace auv::hal {

// What the socket backends hold: the descriptor (closed with the object), the statistics and
// the reason of the last failure.
class SocketBackend {
 public:
  SocketBackend(const SocketBackend&) = delete;
  SocketBackend& operator=(const SocketBackend&) = delete;

  void close();
  const std::string& error() const { return error_; }
  BusStats stats() const { return stats_; }
  int fd() const { return fd_; }

 protected:
  SocketBackend() = default;
  ~SocketBackend() { close(); }

  int fd_ = -1;
  BusStats stats_{};
  std::string error_;
};

// Milliseconds left until deadline_us, rounded up; 0 once it has passed.
int remaining_ms(std::uint64_t deadline_us);

// Sends one packet. A full queue (EAGAIN, ENOBUFS) waits for room until the deadline:
// kTimeout then; any other failure is kError.
SendResult send_packet(int fd, const void* packet, std::size_t size, std::uint64_t deadline_us);

// Counts a send's result in the backend's statistics.
inline void count_send(SendResult r, BusStats* stats) {
  if (r == SendResult::kSent) ++stats->tx;
  if (r == SendResult::kTimeout) ++stats->tx_timeout;
  if (r == SendResult::kError) ++stats->tx_error;
}

struct ReceivedPacket {
  std::size_t size = 0;
  std::uint64_t stamp_us = 0;    // the kernel's receive time (or the read time without one)
  bool has_drop_count = false;   // SO_RXQ_OVFL came with this packet
  std::uint32_t drop_count = 0;  // the kernel's cumulative drop counter
};

// Receives one packet into buf (at most cap bytes), waiting until the deadline: kTimeout then.
// kError on a socket error or when the peer has closed the connection.
RecvResult receive_packet(int fd, void* buf, std::size_t cap, std::uint64_t deadline_us,
                          ReceivedPacket* out);

}  // namespace auv::hal
