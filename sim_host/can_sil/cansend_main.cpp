// auv_cansend: cansend for any of our buses, including the userspace hub.
//   auv_cansend hub:sil0 101#            (a classic frame without data: malformed for us)
//   auv_cansend socketcan:vcan0 120##1DEADBEEF...
// The frame is written as in candump/cansend (id#data, id##Fdata).
#include <cstdio>
#include <iostream>
#include <string>

#include "hal/linux/linux_clock.hpp"
#include "sim_host/can_sil/candump_log.hpp"
#include "sim_host/can_sil/host_bus.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: auv_cansend BUS FRAME   (BUS: socketcan:IFACE | hub:NAME)\n");
    return 2;
  }
  auv::sim::LogRecord r;
  std::string err;
  if (!auv::sim::parse_candump(std::string("(0.0) x ") + argv[2], &r, &err)) {
    std::fprintf(stderr, "error: frame '%s': %s\n", argv[2], err.c_str());
    return 2;
  }
  try {
    auto bus = auv::sim::open_host_bus(argv[1], true);
    const auto res = bus->send(r.frame, auv::hal::MonotonicClock{}.now_us() + 1000000);
    if (res != auv::hal::SendResult::kSent) {
      std::fprintf(stderr, "error: send: %s\n", auv::hal::to_string(res));
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
