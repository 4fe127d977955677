// Start-up check of the CAN interface a vehicle configuration names: it must exist, be a CAN
// interface, be up, and match the configured frame mode (an FD controller has a 72-byte MTU).
// The program never configures bit timing itself, so a wrong interface is an error that names
// the interface and gives the command that brings it up, before anything is sent.
#pragma once

#include <cstddef>

#include "firmware/config/vehicle_config.hpp"

namespace auv::config {

// Returns true if `can.interface` is usable as configured; false with a sentence in msg.
bool check_can_interface(const CanSettings& can, char* msg, std::size_t size);

}  // namespace auv::config
