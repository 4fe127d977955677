// The scenario's [[faults]] list (docs/scenario.md, "Faults"), read strictly: every entry names
// its kind, vehicle and window; only the fields of that kind are allowed; a wrong, missing or
// unknown field throws ScenarioError naming the file and the field.
#pragma once

#include <toml++/toml.h>

#include <cstddef>
#include <string>
#include <vector>

#include "sim_host/faults/fault_spec.hpp"

namespace auv::sim {

std::vector<FaultSpec> read_faults(const std::string& file, const toml::node& faults,
                                   std::size_t vehicles);

}  // namespace auv::sim
