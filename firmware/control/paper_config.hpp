// The built-in configuration of Section 5.1 / Table 2: what a vehicle runs before (or without)
// a parameter upload, and what the bare-metal self-test uses. A host test checks that it equals
// the configuration built from sim_host/scenarios/paper.toml.
#pragma once

#include <cstdint>

#include "firmware/control/controller_config.hpp"

namespace auv {

inline constexpr std::uint8_t kPaperVehicleCount = 4;

// Vehicle `index` (0-based, < 4) of the paper's diamond, ring topology (docs/paper_gaps.md).
// Returns kInvalidArgument for an index outside the fleet.
Status paper_controller_config(std::uint8_t index, ControllerConfig* out);

// Initial pose of vehicle `index` in Section 5.1.
Vec5 paper_initial_pose(std::uint8_t index);

}  // namespace auv
