#include "hal/linux/hub_bus.hpp"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>

#include "hal/linux/linux_clock.hpp"
#include "hal/linux/socket_io.hpp"

namespace auv::hal {

std::string hub_address(const std::string& name) {
  return std::string(1, '\0') + "auv_canbus." + name;
}

std::uint32_t hub_socket_address(const std::string& name, sockaddr_un* a) {
  *a = sockaddr_un{};
  a->sun_family = AF_UNIX;
  const std::string path = hub_address(name);
  const std::size_t n = path.size() < sizeof(a->sun_path) ? path.size() : sizeof(a->sun_path);
  std::memcpy(a->sun_path, path.data(), n);
  return static_cast<std::uint32_t>(offsetof(sockaddr_un, sun_path) + n);
}

WireFrame to_wire(const can::CanFrame& f) {
  WireFrame w{};
  w.magic = kWireMagic;
  w.id = f.id;
  w.len = f.len;
  w.flags = static_cast<std::uint8_t>((f.fd ? 1 : 0) | (f.brs ? 2 : 0) | (f.extended ? 4 : 0));
  std::memcpy(w.data, f.data.data(), f.len <= 64 ? f.len : 64);
  return w;
}

bool from_wire(const void* packet, std::size_t size, can::CanFrame* f) {
  if (size != sizeof(WireFrame)) return false;
  WireFrame w;
  std::memcpy(&w, packet, sizeof w);
  if (w.magic != kWireMagic) return false;
  const bool fd = (w.flags & 1) != 0;
  if (fd ? !can::valid_fd_length(w.len) : w.len > 8) return false;
  *f = can::CanFrame{};
  f->id = w.id;
  f->fd = fd;
  f->brs = (w.flags & 2) != 0;
  f->extended = (w.flags & 4) != 0;
  f->len = w.len;
  std::memcpy(f->data.data(), w.data, w.len);
  return true;
}

bool HubBus::open(const std::string& name, std::uint64_t connect_deadline_us) {
  close();
  sockaddr_un a;
  const auto len = static_cast<socklen_t>(hub_socket_address(name, &a));
  for (;;) {
    fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
      error_ = std::string("socket(AF_UNIX): ") + strerror(errno);
      return false;
    }
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), len) == 0) break;
    const int err = errno;
    close();
    if (remaining_ms(connect_deadline_us) == 0) {
      error_ = "connect to hub '" + name + "': " + strerror(err) + " (is auv_canhub " + name +
               " running?)";
      return false;
    }
    usleep(10000);
  }
  const int on = 1;
  setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on);
  return true;
}

HubBus::~HubBus() {
  finish(MonotonicClock{}.now_us() + 200000);
}

void HubBus::finish(std::uint64_t deadline_us) {
  if (fd_ < 0) return;
  if (::shutdown(fd_, SHUT_WR) == 0) {
    for (;;) {
      unsigned char packet[sizeof(WireFrame) + 8];
      ReceivedPacket got;
      if (receive_packet(fd_, packet, sizeof packet, deadline_us, &got) != RecvResult::kFrame) {
        break;  // the hub closed its end (or the deadline passed)
      }
    }
  }
  close();
}

SendResult HubBus::send(const can::CanFrame& f, std::uint64_t deadline_us) {
  if (fd_ < 0 || (f.fd ? !can::valid_fd_length(f.len) : f.len > 8)) {
    ++stats_.tx_error;
    return SendResult::kError;
  }
  const WireFrame w = to_wire(f);
  const SendResult r = send_packet(fd_, &w, sizeof w, deadline_us);
  count_send(r, &stats_);
  return r;
}

RecvResult HubBus::receive(can::CanFrame* f, std::uint64_t deadline_us) {
  if (fd_ < 0) return RecvResult::kError;
  for (;;) {
    unsigned char packet[sizeof(WireFrame) + 8];
    ReceivedPacket got;
    const RecvResult r = receive_packet(fd_, packet, sizeof packet, deadline_us, &got);
    if (r == RecvResult::kError) ++stats_.rx_error;  // includes the hub going away
    if (r != RecvResult::kFrame) return r;
    if (!from_wire(packet, got.size, f)) {
      ++stats_.rx_error;
      continue;
    }
    if (!passes(filters_, filter_count_, f->id)) continue;
    f->stamp_us = got.stamp_us;
    ++stats_.rx;
    return RecvResult::kFrame;
  }
}

bool HubBus::set_filters(const CanFilter* filters, std::size_t n) {
  if (n > sizeof filters_ / sizeof filters_[0]) return false;
  for (std::size_t k = 0; k < n; ++k) filters_[k] = filters[k];
  filter_count_ = n;
  return true;
}

}  // namespace auv::hal
