// Writes a run's log as CSV: one row per control instant, columns per vehicle (see header).
#pragma once

#include <string>

#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {

// Returns false (with errno set) if the file cannot be written.
bool write_run_csv(const std::string& path, const RunLog& log);

}  // namespace auv::sim
