// Reads a vehicle configuration file from disk into the firmware's VehicleConfig, with the
// same errors as the in-memory reader plus the file's own (missing, unreadable, too large).
// The file's text goes into a fixed static buffer: nothing is allocated.
#pragma once

#include "firmware/config/vehicle_config.hpp"

namespace auv::config {

inline constexpr std::size_t kMaxConfigFileBytes = 64 * 1024;

// Returns true and fills *out on success; false with *error filled otherwise (*out untouched).
bool load_vehicle_config(const char* path, VehicleConfig* out, ConfigError* error);

}  // namespace auv::config
