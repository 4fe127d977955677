#include "hal/linux/hub_bus.hpp"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <deque>
#include <vector>

#include "hal/linux/linux_clock.hpp"

namespace auv::hal {
namespace {

int remaining_ms(std::uint64_t deadline_us) {
  const std::uint64_t now = MonotonicClock{}.now_us();
  if (deadline_us <= now) return 0;
  return static_cast<int>((deadline_us - now + 999) / 1000);
}

socklen_t make_addr(const std::string& name, sockaddr_un* a) {
  *a = sockaddr_un{};
  a->sun_family = AF_UNIX;
  const std::string path = hub_address(name);
  const std::size_t n = path.size() < sizeof(a->sun_path) ? path.size() : sizeof(a->sun_path);
  std::memcpy(a->sun_path, path.data(), n);
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n);
}

}  // namespace

std::string hub_address(const std::string& name) {
  return std::string(1, '\0') + "auv_canbus." + name;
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

HubBus::~HubBus() {
  close();
}

void HubBus::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool HubBus::open(const std::string& name, std::uint64_t connect_deadline_us) {
  close();
  sockaddr_un a;
  const socklen_t len = make_addr(name, &a);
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

SendResult HubBus::send(const can::CanFrame& f, std::uint64_t deadline_us) {
  if (fd_ < 0 || (f.fd ? !can::valid_fd_length(f.len) : f.len > 8)) {
    ++stats_.tx_error;
    return SendResult::kError;
  }
  const WireFrame w = to_wire(f);
  for (;;) {
    const ssize_t n = ::send(fd_, &w, sizeof w, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(sizeof w)) {
      ++stats_.tx;
      return SendResult::kSent;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const int ms = remaining_ms(deadline_us);
      if (ms == 0) {
        ++stats_.tx_timeout;
        return SendResult::kTimeout;
      }
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, ms);
      continue;
    }
    ++stats_.tx_error;
    return SendResult::kError;
  }
}

RecvResult HubBus::receive(can::CanFrame* f, std::uint64_t deadline_us) {
  if (fd_ < 0) return RecvResult::kError;
  for (;;) {
    unsigned char packet[sizeof(WireFrame) + 8];
    iovec iov{packet, sizeof packet};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n == 0) {  // the hub went away
      ++stats_.rx_error;
      return RecvResult::kError;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        ++stats_.rx_error;
        return RecvResult::kError;
      }
      const int ms = remaining_ms(deadline_us);
      if (ms == 0) return RecvResult::kTimeout;
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, ms);
      continue;
    }
    if (!from_wire(packet, static_cast<std::size_t>(n), f)) {
      ++stats_.rx_error;
      continue;
    }
    if (!passes(filters_, filter_count_, f->id)) continue;
    f->stamp_us = realtime_us();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        f->stamp_us = static_cast<std::uint64_t>(tv.tv_sec) * 1000000ull +
                      static_cast<std::uint64_t>(tv.tv_usec);
      }
    }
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

int run_hub(const std::string& name, const volatile bool* stop, bool exit_when_empty) {
  const int listener = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  sockaddr_un a;
  const socklen_t len = make_addr(name, &a);
  if (listener < 0 || ::bind(listener, reinterpret_cast<sockaddr*>(&a), len) != 0 ||
      ::listen(listener, 64) != 0) {
    std::fprintf(stderr, "auv_canhub: cannot listen on bus '%s': %s\n", name.c_str(),
                 strerror(errno));
    return 1;
  }
  struct Client {
    int fd;
    std::deque<WireFrame> out;
  };
  std::vector<Client> clients;
  bool had_client = false;
  while (!*stop) {
    std::vector<pollfd> p;
    p.push_back({listener, POLLIN, 0});
    for (const Client& c : clients) {
      p.push_back({c.fd, static_cast<short>(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
    }
    if (::poll(p.data(), p.size(), 100) < 0 && errno != EINTR) break;
    if (p[0].revents & POLLIN) {
      for (;;) {
        const int c = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (c < 0) break;
        clients.push_back({c, {}});
        had_client = true;
      }
    }
    std::vector<bool> dead(clients.size(), false);
    for (std::size_t k = 0; k + 1 < p.size() && k < clients.size(); ++k) {
      const short ev = p[k + 1].revents;
      if (ev & POLLIN) {
        // Read what is there now (bounded, so that one client cannot starve the others).
        for (int burst = 0; burst < 256; ++burst) {
          WireFrame w;
          const ssize_t n = ::recv(clients[k].fd, &w, sizeof w, MSG_DONTWAIT);
          if (n == 0) {
            dead[k] = true;
            break;
          }
          if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) dead[k] = true;
            break;
          }
          can::CanFrame f;
          if (!from_wire(&w, static_cast<std::size_t>(n), &f)) continue;  // not a frame
          for (std::size_t j = 0; j < clients.size(); ++j) {
            if (j != k) clients[j].out.push_back(w);
          }
        }
      } else if (ev & (POLLHUP | POLLERR)) {
        dead[k] = true;
      }
    }
    for (std::size_t k = 0; k < clients.size(); ++k) {
      Client& c = clients[k];
      while (!c.out.empty() && !dead[k]) {
        const ssize_t n =
            ::send(c.fd, &c.out.front(), sizeof(WireFrame), MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n == static_cast<ssize_t>(sizeof(WireFrame))) {
          c.out.pop_front();
        } else {
          if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) dead[k] = true;
          break;
        }
      }
    }
    for (std::size_t k = clients.size(); k-- > 0;) {
      if (dead[k]) {
        ::close(clients[k].fd);
        clients.erase(clients.begin() + static_cast<std::ptrdiff_t>(k));
      }
    }
    if (exit_when_empty && had_client && clients.empty()) break;
  }
  for (Client& c : clients) ::close(c.fd);
  ::close(listener);
  return 0;
}

}  // namespace auv::hal
