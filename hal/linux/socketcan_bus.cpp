#include "hal/linux/socketcan_bus.hpp"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <vector>

#include "hal/linux/socket_io.hpp"

namespace auv::hal {

bool SocketCanBus::open(const std::string& ifname, bool fd_frames) {
  close();
  fd_frames_ = fd_frames;
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    error_ = std::string("socket(PF_CAN): ") + strerror(errno);
    return false;
  }
  const int on = 1;
  if (fd_frames && setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
    error_ = std::string("CAN_RAW_FD_FRAMES: ") + strerror(errno);
    close();
    return false;
  }
  if (setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0 ||
      setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) {
    error_ = std::string("SO_TIMESTAMP/SO_RXQ_OVFL: ") + strerror(errno);
    close();
    return false;
  }
  ifreq ifr{};
  if (ifname.size() >= IFNAMSIZ) {
    error_ = "interface name too long: " + ifname;
    close();
    return false;
  }
  std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd_, SIOCGIFINDEX, &ifr) != 0) {
    error_ = "interface " + ifname + ": " + strerror(errno);
    close();
    return false;
  }
  size_receive_queue();
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    error_ = "bind " + ifname + ": " + strerror(errno);
    close();
    return false;
  }
  return true;
}

void SocketCanBus::size_receive_queue() {
  // SO_RCVBUF is capped by net.core.rmem_max; SO_RCVBUFFORCE (CAP_NET_ADMIN) is not. The
  // kernel doubles the value asked for (its bookkeeping overhead) and reports the doubled one.
  const int want = static_cast<int>(kReceiveBufferBytes / 2);
  int got = 0;
  socklen_t len = sizeof got;
  if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) == 0 &&
      getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &got, &len) == 0 &&
      static_cast<std::size_t>(got) < kReceiveBufferBytes) {
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want);  // fails unprivileged
  }
  len = sizeof got;
  if (getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &got, &len) == 0 && got > 0) {
    receive_buffer_bytes_ = static_cast<std::size_t>(got);
  }
}

SendResult SocketCanBus::send(const can::CanFrame& f, std::uint64_t deadline_us) {
  if (fd_ < 0 || (f.fd && !fd_frames_) || (f.fd ? !can::valid_fd_length(f.len) : f.len > 8)) {
    ++stats_.tx_error;
    return SendResult::kError;
  }
  canfd_frame out{};
  out.can_id = f.id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (f.extended) out.can_id |= CAN_EFF_FLAG;
  out.len = f.len;
  if (f.fd && f.brs) out.flags = CANFD_BRS;
  std::memcpy(out.data, f.data.data(), f.len);
  const std::size_t size = f.fd ? CANFD_MTU : CAN_MTU;
  const SendResult r = send_packet(fd_, &out, size, deadline_us);
  count_send(r, &stats_);
  return r;
}

RecvResult SocketCanBus::receive(can::CanFrame* f, std::uint64_t deadline_us) {
  if (fd_ < 0) return RecvResult::kError;
  for (;;) {
    canfd_frame in{};
    ReceivedPacket got;
    const RecvResult r = receive_packet(fd_, &in, sizeof in, deadline_us, &got);
    if (r == RecvResult::kError) ++stats_.rx_error;
    if (r != RecvResult::kFrame) return r;
    if (got.has_drop_count) {
      stats_.rx_overflow += got.drop_count - last_ovfl_;  // the kernel's counter is cumulative
      last_ovfl_ = got.drop_count;
    }
    // The frame kind comes from the read size: CAN_MTU classic, CANFD_MTU FD.
    if (got.size != CAN_MTU && got.size != CANFD_MTU) {
      ++stats_.rx_error;
      continue;
    }
    *f = can::CanFrame{};
    f->fd = got.size == CANFD_MTU;
    f->extended = (in.can_id & CAN_EFF_FLAG) != 0;
    f->id = in.can_id & (f->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    if ((in.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) f->extended = true;  // not ours
    f->len = in.len > (f->fd ? 64 : 8) ? static_cast<std::uint8_t>(f->fd ? 64 : 8) : in.len;
    f->brs = f->fd && (in.flags & CANFD_BRS) != 0;
    std::memcpy(f->data.data(), in.data, f->len);
    f->stamp_us = got.stamp_us;
    ++stats_.rx;
    return RecvResult::kFrame;
  }
}

bool SocketCanBus::set_filters(const CanFilter* filters, std::size_t n) {
  if (fd_ < 0) return false;
  std::vector<can_filter> k(n);
  for (std::size_t i = 0; i < n; ++i) {
    k[i].can_id = filters[i].id;
    k[i].can_mask = filters[i].mask | CAN_EFF_FLAG | CAN_RTR_FLAG;  // standard data frames only
  }
  if (n == 0) {
    can_filter all{0, 0};
    return setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof all) == 0;
  }
  return setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(),
                    static_cast<socklen_t>(n * sizeof(can_filter))) == 0;
}

}  // namespace auv::hal
