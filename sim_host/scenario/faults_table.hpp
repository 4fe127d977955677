// The scenario's [[faults]] list (docs/scenario.md, "Faults"), read strictly: every entry names
// its kind, vehicle and window; only the fields of that kind are allowed; a wrong, missing or
// unknown field throws ScenarioError naming the file and the field.
#pragma once

#include <toml++/toml.h>

#include <cstddef>
#include <string>
#include <vector>

#include "sim_host/faults/fault_spec.hpp"
#include "sim_host/faults/fleet_event.hpp"

namespace auv::sim {

std::vector<FaultSpec> read_faults(const std::string& file, const toml::node& faults,
                                   std::size_t vehicles);

// The scenario's [[fleet_event]] list: kind "lost" or "joins", vehicle, at (s, inside the run);
// "joins" may state its entry pose (eta; depth and pitch inside the state box). Per vehicle the
// events are in time order and alternate. A wrong, missing or unknown field throws
// ScenarioError naming the file and the field.
std::vector<FleetEvent> read_fleet_events(const std::string& file, const toml::node& events,
                                          std::size_t vehicles, double duration, double z_min,
                                          double z_max, double theta_max);

}  // namespace auv::sim
