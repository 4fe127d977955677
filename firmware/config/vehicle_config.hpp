// A vehicle's configuration file (/etc/auv-fw/vehicle.toml): who the vehicle is, which CAN
// interface it talks on and how, how its loop is scheduled, and everything its controller is
// configured with. Read with the heap-free TOML subset reader (toml_lite.hpp), so the same path
// serves the Linux vehicle program and, later, a microcontroller reading from flash.
//
// Every key is optional; a key not given keeps the firmware's default: the paper's Section 5.1
// / Table 2 configuration (paper_controller_config) for the vehicle's number, FD CAN at
// 1 / 5 Mbit/s on can0, normal scheduling. Unknown keys and tables are refused, as are values of
// the wrong type or outside their range; a bad file fills a ConfigError naming the file, the
// line, the field and what was expected, and leaves the output untouched.
// packaging/vehicle.toml lists every key with its default; docs/deploy.md explains them.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/config/config_error.hpp"

namespace auv::config {

inline constexpr std::size_t kMaxInterfaceName = 15;  // IFNAMSIZ - 1 on Linux

// The CAN link as the vehicle expects it. The program does not configure the controller's bit
// timing itself (that needs CAP_NET_ADMIN); can_link_command() gives the `ip link` line that
// does, and the program checks that the interface is up.
struct CanSettings {
  char interface[kMaxInterfaceName + 1] = "can0";
  can::FrameMode mode = can::FrameMode::kFd;
  std::uint32_t bitrate = 1000000;       // arbitration phase (classic: the only phase), bit/s
  std::uint32_t data_bitrate = 5000000;  // FD data phase, bit/s (unused in classic mode)
};

// How the Linux loop is scheduled (firmware/linux/rt_loop.hpp).
struct RealtimeSettings {
  int priority = 0;         // SCHED_FIFO priority 1..99; 0: normal scheduling (SCHED_OTHER)
  int cpu = -1;             // pin the loop to this CPU; -1: no affinity
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE) before the loop
};

struct VehicleConfig {
  std::uint8_t vehicle_number = 1;  // 1-based, as printed on the vehicle (index + 1)
  std::uint8_t fleet_size = 4;      // vehicles in the formation the file describes
  CanSettings can{};
  RealtimeSettings realtime{};
  AppConfig app{};  // app.controller.vehicle_index == vehicle_number - 1
};

// The configuration with every default: the paper's vehicle `number` (1..4).
VehicleConfig default_vehicle_config(std::uint8_t number = 1);

// Reads text[0, size) (the file's contents; `file` names it in errors) into *out. Returns true on
// success; on failure fills *error and leaves *out as it was.
bool read_vehicle_config(const char* text, std::size_t size, const char* file, VehicleConfig* out,
                         ConfigError* error);

// The command that brings the interface up with the configured bit timing, e.g.
// "ip link set can0 up type can bitrate 1000000 dbitrate 5000000 fd on". Returns false when
// it does not fit in `size` bytes.
bool can_link_command(const CanSettings& can, char* buffer, std::size_t size);

}  // namespace auv::config
