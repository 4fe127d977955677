// auv_cansend: cansend for any of our buses, including the userspace hub.
//   auv_cansend hub:sil0 101#            (a classic frame without data: malformed for us)
//   auv_cansend socketcan:vcan0 120##1DEADBEEF...
// The frame is written as in candump/cansend (id#data, id##Fdata).
#include <cstdio>
#include <iostream>
#include <string>

#include "hal/linux/bus_spec.hpp"
#include "hal/linux/candump_log.hpp"
#include "hal/linux/linux_clock.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: auv_cansend BUS FRAME   (BUS: socketcan:IFACE | hub:NAME)\n");
    return 2;
  }
  auv::hal::LogRecord r;
  std::string err;
  if (!auv::hal::parse_candump(std::string("(0.0) x ") + argv[2], &r, &err)) {
    std::fprintf(stderr, "error: frame '%s': %s\n", argv[2], err.c_str());
    return 2;
  }
  auv::hal::BusSpec spec;
  if (!auv::hal::parse_bus_spec(argv[1], &spec, &err)) {
    std::fprintf(stderr, "error: bus: %s\n", err.c_str());
    return 2;
  }
  auv::hal::SendResult res = auv::hal::SendResult::kError;
  if (!auv::hal::open_bus(spec, true, 5000000, &err, [&](auto& bus) {
        res = bus.send(r.frame, auv::hal::MonotonicClock{}.now_us() + 1000000);
      })) {
    std::cerr << "error: " << err << "\n";
    return 3;
  }
  if (res != auv::hal::SendResult::kSent) {
    std::fprintf(stderr, "error: send: %s\n", auv::hal::to_string(res));
    return 1;
  }
  return 0;
}
