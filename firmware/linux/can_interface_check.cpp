#include "firmware/linux/can_interface_check.hpp"

#include <errno.h>
#include <linux/can.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>

namespace auv::config {

bool check_can_interface(const CanSettings& can, char* msg, std::size_t size) {
  char up[160];
  if (!can_link_command(can, up, sizeof up)) up[0] = '\0';
  if (if_nametoindex(can.interface) == 0) {
    std::snprintf(msg, size,
                  "can.interface: no interface '%s' on this machine (a CAN controller and its "
                  "driver are needed; see ip link)",
                  can.interface);
    return false;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    std::snprintf(msg, size, "can.interface: socket: %s", strerror(errno));
    return false;
  }
  ifreq r{};
  std::snprintf(r.ifr_name, IFNAMSIZ, "%s", can.interface);
  bool ok = true;
  if (::ioctl(fd, SIOCGIFHWADDR, &r) != 0 || r.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    std::snprintf(msg, size, "can.interface: '%s' is not a CAN interface", can.interface);
    ok = false;
  }
  if (ok) {
    std::snprintf(r.ifr_name, IFNAMSIZ, "%s", can.interface);
    if (::ioctl(fd, SIOCGIFFLAGS, &r) != 0 || (r.ifr_flags & IFF_UP) == 0) {
      std::snprintf(msg, size, "can.interface: '%s' is down (bring it up first: %s)", can.interface,
                    up);
      ok = false;
    }
  }
  if (ok && can.mode == can::FrameMode::kFd) {
    std::snprintf(r.ifr_name, IFNAMSIZ, "%s", can.interface);
    if (::ioctl(fd, SIOCGIFMTU, &r) == 0 && r.ifr_mtu != static_cast<int>(CANFD_MTU)) {
      std::snprintf(msg, size,
                    "can.mode: \"fd\" but '%s' is a classic CAN interface (MTU %d; FD needs %d: "
                    "%s, or set can.mode = \"classic\")",
                    can.interface, r.ifr_mtu, static_cast<int>(CANFD_MTU), up);
      ok = false;
    }
  }
  ::close(fd);
  return ok;
}

}  // namespace auv::config
