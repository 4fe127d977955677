// The one place a bus name from the command line is understood: "socketcan:IFACE" (a bare name
// also means SocketCAN) or "hub:NAME" (the userspace bus, hal/linux/hub_bus.hpp). open_bus()
// opens the backend the spec names and hands it to a callback as its concrete type, so the
// code that uses the bus stays a template over the HAL bus (no virtual interface).
#pragma once

#include <string>
#include <utility>

#include "hal/bus_contract.hpp"
#include "hal/linux/hub_bus.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/linux/socketcan_bus.hpp"

namespace auv::hal {

enum class BusKind { kSocketCan, kHub };

struct BusSpec {
  BusKind kind = BusKind::kSocketCan;
  std::string name;  // interface (socketcan) or bus name (hub)
};

// False with *error set for an unknown kind or an empty name.
inline bool parse_bus_spec(const std::string& text, BusSpec* out, std::string* error) {
  const std::size_t colon = text.find(':');
  const std::string kind = colon == std::string::npos ? "socketcan" : text.substr(0, colon);
  out->name = colon == std::string::npos ? text : text.substr(colon + 1);
  if (kind == "socketcan") {
    out->kind = BusKind::kSocketCan;
  } else if (kind == "hub") {
    out->kind = BusKind::kHub;
  } else {
    *error = "unknown bus '" + text + "' (expected socketcan:IFACE or hub:NAME)";
    return false;
  }
  if (out->name.empty()) {
    *error = "bus '" + text + "': empty interface or bus name";
    return false;
  }
  return true;
}

// Opens the bus (SocketCAN with CAN FD frames if fd_frames; the hub waits up to
// hub_connect_us for its server) and calls use(bus). False with *error set if it cannot open.
template <class Use>
bool open_bus(const BusSpec& spec, bool fd_frames, std::uint64_t hub_connect_us, std::string* error,
              Use&& use) {
  static_assert(is_can_bus_v<SocketCanBus> && is_can_bus_v<HubBus>,
                "the Linux backends must meet the bus contract");
  if (spec.kind == BusKind::kSocketCan) {
    SocketCanBus bus;
    if (!bus.open(spec.name, fd_frames)) {
      *error = bus.error();
      return false;
    }
    std::forward<Use>(use)(bus);
    return true;
  }
  HubBus bus;
  if (!bus.open(spec.name, MonotonicClock{}.now_us() + hub_connect_us)) {
    *error = bus.error();
    return false;
  }
  std::forward<Use>(use)(bus);
  return true;
}

}  // namespace auv::hal
