#include "firmware/linux/sd_notify.hpp"

#include <errno.h>
#include <stddef.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace auv::rt {
namespace {

bool parse_u64(const char* s, std::uint64_t* out) {
  if (s == nullptr || *s == '\0') return false;
  std::uint64_t v = 0;
  for (const char* p = s; *p != '\0'; ++p) {
    if (*p < '0' || *p > '9') return false;
    const auto d = static_cast<std::uint64_t>(*p - '0');
    if (v > (UINT64_MAX - d) / 10) return false;
    v = v * 10 + d;
  }
  *out = v;
  return true;
}

}  // namespace

SdNotifier::~SdNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

bool SdNotifier::open(const char* address, char* msg, std::size_t size) {
  const std::size_t n = strlen(address);
  if (n == 0 || n >= sizeof(sockaddr_un::sun_path) || (address[0] != '/' && address[0] != '@')) {
    std::snprintf(msg, size,
                  "NOTIFY_SOCKET: expected an absolute socket path or @name shorter than %zu "
                  "bytes, got \"%s\"",
                  sizeof(sockaddr_un::sun_path), address);
    return false;
  }
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    std::snprintf(msg, size, "NOTIFY_SOCKET: socket(AF_UNIX): %s", strerror(errno));
    return false;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  memcpy(address_, address, n);
  if (address_[0] == '@') address_[0] = '\0';  // abstract namespace
  address_len_ = n;
  return true;
}

bool SdNotifier::open_from_environment(char* msg, std::size_t size) {
  if (size > 0) msg[0] = '\0';
  const char* wd = std::getenv("WATCHDOG_USEC");
  if (wd != nullptr) {
    std::uint64_t usec = 0;
    if (!parse_u64(wd, &usec) || usec == 0) {
      std::snprintf(msg, size, "WATCHDOG_USEC: expected a positive integer, got \"%s\"", wd);
      return false;
    }
    // WATCHDOG_PID names the process the watchdog is meant for (a child must not kick).
    const char* pid = std::getenv("WATCHDOG_PID");
    std::uint64_t p = 0;
    if (pid == nullptr || (parse_u64(pid, &p) && p == static_cast<std::uint64_t>(getpid()))) {
      watchdog_usec_ = usec;
    }
  }
  const char* sock = std::getenv("NOTIFY_SOCKET");
  if (sock == nullptr) return true;  // not under systemd notification: inactive
  return open(sock, msg, size);
}

bool SdNotifier::notify(const char* state) {
  if (fd_ < 0) return true;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  memcpy(addr.sun_path, address_, address_len_);
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_len_);
  const std::size_t n = strlen(state);
  for (;;) {
    const ssize_t sent =
        ::sendto(fd_, state, n, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr), len);
    if (sent == static_cast<ssize_t>(n)) return true;
    if (sent < 0 && errno == EINTR) continue;
    return false;
  }
}

bool SdNotifier::kick_watchdog(std::uint64_t now_us) {
  if (watchdog_usec_ == 0) return true;
  if (kicked_ && now_us - last_kick_us_ < watchdog_usec_ / 2) return true;
  kicked_ = true;
  last_kick_us_ = now_us;
  ++kicks_;
  return notify("WATCHDOG=1");
}

}  // namespace auv::rt
