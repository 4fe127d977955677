#include "hal/linux/socket_io.hpp"

#include <errno.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstring>

#include "hal/linux/linux_clock.hpp"

namespace auv::hal {

void SocketBackend::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

int remaining_ms(std::uint64_t deadline_us) {
  const std::uint64_t now = MonotonicClock{}.now_us();
  if (deadline_us <= now) return 0;
  return static_cast<int>((deadline_us - now + 999) / 1000);
}

SendResult send_packet(int fd, const void* packet, std::size_t size, std::uint64_t deadline_us) {
  for (;;) {
    const ssize_t n = ::send(fd, packet, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(size)) return SendResult::kSent;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
      const int ms = remaining_ms(deadline_us);
      if (ms == 0) return SendResult::kTimeout;
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, ms);
      continue;
    }
    return SendResult::kError;
  }
}

RecvResult receive_packet(int fd, void* buf, std::size_t cap, std::uint64_t deadline_us,
                          ReceivedPacket* out) {
  for (;;) {
    iovec iov{buf, cap};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT);
    if (n == 0) return RecvResult::kError;  // a connected peer went away
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return RecvResult::kError;
      const int ms = remaining_ms(deadline_us);
      if (ms == 0) return RecvResult::kTimeout;
      pollfd p{fd, POLLIN, 0};
      ::poll(&p, 1, ms);
      continue;
    }
    *out = ReceivedPacket{};
    out->size = static_cast<std::size_t>(n);
    out->stamp_us = realtime_us();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        out->stamp_us = static_cast<std::uint64_t>(tv.tv_sec) * 1000000ull +
                        static_cast<std::uint64_t>(tv.tv_usec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::memcpy(&out->drop_count, CMSG_DATA(c), sizeof out->drop_count);
        out->has_drop_count = true;
      }
    }
    return RecvResult::kFrame;
  }
}

}  // namespace auv::hal
