// Userspace CAN bus between processes on one host, for kernels without CAN (AF_CAN fails with
// EAFNOSUPPORT, no vcan): a hub process (sim_host/tools/can_hub, `auv_canhub NAME`) listens on the
// abstract UNIX SOCK_SEQPACKET address "\0auv_canbus.NAME"; every client connects to it. A
// frame a client sends is relayed to every other client in the order the hub received it
// (one total order, like a CAN bus), never back to the sender. Each packet is one WireFrame.
// The hub keeps a FIFO per client and never blocks on a slow client; receive filters are
// applied on the client side. Deadlines are CLOCK_MONOTONIC microseconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"
#include "hal/linux/socket_io.hpp"

struct sockaddr_un;

namespace auv::hal {

struct WireFrame {
  std::uint32_t magic;  // kWireMagic
  std::uint32_t id;
  std::uint8_t len;
  std::uint8_t flags;  // bit 0 FD, bit 1 BRS, bit 2 extended id
  std::uint8_t reserved[2];
  std::uint8_t data[64];
};
inline constexpr std::uint32_t kWireMagic = 0x43565541;  // "AUVC"

std::string hub_address(const std::string& name);  // the abstract socket name (leading NUL)
// Fills the socket address of bus `name` (for the hub and its clients); returns its length.
std::uint32_t hub_socket_address(const std::string& name, sockaddr_un* out);
WireFrame to_wire(const can::CanFrame& f);
// False for a packet that is not a well-formed WireFrame (wrong size, magic, length).
bool from_wire(const void* packet, std::size_t size, can::CanFrame* f);

class HubBus : public SocketBackend {
 public:
  HubBus() = default;
  // Closes gracefully (finish()), so that the last frames sent reach the hub.
  ~HubBus();

  // Connects to the hub of bus `name`, retrying until connect_deadline_us (the hub may still
  // be starting).
  bool open(const std::string& name, std::uint64_t connect_deadline_us = 0);

  SendResult send(const can::CanFrame& f, std::uint64_t deadline_us);
  RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us);
  bool set_filters(const CanFilter* filters, std::size_t n);

  // Ends the connection without losing what was sent: a UNIX socket closed with unread frames
  // in its receive queue resets the connection (ECONNRESET at the hub), and the hub then drops
  // the frames it had not read yet. So: shut down the sending side, discard what arrives until
  // the hub closes its end (at most until deadline_us), then close.
  void finish(std::uint64_t deadline_us);

 private:
  CanFilter filters_[16]{};
  std::size_t filter_count_ = 0;
};

}  // namespace auv::hal
