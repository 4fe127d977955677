// libFuzzer target: the vehicle configuration reader (firmware/config/vehicle_config.hpp). Any
// byte string is a vehicle.toml. Oracle: the reader either refuses it with a non-empty message
// naming the file and leaves the output as it was, or returns a configuration whose vehicle
// number fits the fleet, whose controller configuration validates, and with which the vehicle
// program initialises. A crash or sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/config/vehicle_config.hpp"

namespace {

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "vehicle_config oracle: %s\n", what);
  std::abort();
}

auv::VehicleApp g_app;  // ~100 KB: static, as on the vehicle

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace auv::config;
  const VehicleConfig before = default_vehicle_config(3);
  VehicleConfig c = before;
  ConfigError e;
  const bool ok =
      read_vehicle_config(reinterpret_cast<const char*>(data), size, "fuzz.toml", &c, &e);
  if (!ok) {
    if (e.message[0] == '\0') finding("refused without a message");
    if (std::strncmp(e.message, "fuzz.toml", 9) != 0) finding("message does not name the file");
    if (c.vehicle_number != before.vehicle_number || c.fleet_size != before.fleet_size ||
        c.app.controller.scheme != before.app.controller.scheme ||
        c.app.nav_timeout != before.app.nav_timeout) {
      finding("a refused file changed the output");
    }
    return 0;
  }
  if (c.vehicle_number < 1 || c.vehicle_number > c.fleet_size) finding("vehicle number");
  if (c.app.controller.vehicle_index != c.vehicle_number - 1) finding("vehicle index");
  if (auv::validate(c.app.controller) != auv::Status::kOk) finding("controller config invalid");
  // A scheme left out of this build is refused by init(); any other refusal is a finding.
  const auv::Status s = g_app.init(c.app);
  if (s != auv::Status::kOk && auv::scheme_compiled(c.app.controller.scheme)) {
    std::fprintf(stderr, "init: %s\n", auv::to_string(s));
    finding("an accepted configuration does not initialise the vehicle program");
  }
  return 0;
}
