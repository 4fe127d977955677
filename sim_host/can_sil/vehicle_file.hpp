// The simulator's side of a vehicle's configuration: each vehicle of a scenario as the
// vehicle.toml file (firmware/config/vehicle_config.hpp, the format of /etc/auv-fw/vehicle.toml)
// that its firmware reads with --config. The SIL configures its firmware the way a real vehicle
// is configured; nothing of the scenario reaches the firmware as a C++ struct.
//
// Every number is written in the shortest form that the firmware's reader turns back into the
// same double (checked for each value), so the configuration a firmware reads equals the one
// run_sil() builds in memory bit for bit; the text is read back before it is handed out, and a
// scenario value the file cannot carry is an error naming the vehicle and field.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "firmware/config/vehicle_config.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// What the file says beyond the scenario: the CAN link and the scheduling of the vehicle loop.
struct VehicleFileOptions {
  can::FrameMode frame_mode = can::FrameMode::kFd;
  std::string interface = "vcan0";
  std::uint32_t bitrate = 1000000;
  std::uint32_t data_bitrate = 5000000;
  // SIL processes share the machine with the simulator: normal scheduling, no mlockall.
  int priority = 0;
  int cpu = -1;
  bool lock_memory = false;
};

// The vehicle.toml text of vehicle i (0-based). Throws std::runtime_error for a scenario value
// the file cannot carry exactly.
std::string vehicle_file_text(const Scenario& s, std::size_t i, const VehicleFileOptions& o);

// The configuration the firmware reads from that text (read_vehicle_config): what the in-process
// SIL initialises its VehicleApps with, so that both SIL modes go through the file.
config::VehicleConfig vehicle_file_config(const Scenario& s, std::size_t i,
                                          const VehicleFileOptions& o);

// Writes DIR/vehicleN.toml (N = 1..vehicles) and returns the paths. Throws on an I/O error.
std::vector<std::string> write_vehicle_files(const Scenario& s, const std::string& dir,
                                             const VehicleFileOptions& o);

}  // namespace auv::sim
