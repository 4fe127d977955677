#include "sim_host/tools/can_hub/hub_server.hpp"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <deque>
#include <vector>

#include "hal/linux/hub_bus.hpp"

namespace auv::tools {

using hal::from_wire;
using hal::WireFrame;

int run_hub(const std::string& name, const volatile bool* stop, bool exit_when_empty) {
  const int listener = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  sockaddr_un a;
  const auto len = static_cast<socklen_t>(hal::hub_socket_address(name, &a));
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

}  // namespace auv::tools
