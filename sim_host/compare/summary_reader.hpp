// Reads back a summary.json written by summary_json() (or the "not available" stub written by
// `auv_sil compare`) into a table row. Used by the Monte Carlo merge, which may run on another
// machine than the seeds did. Only the subset of JSON those files use is accepted: one flat
// object of numbers, null, true/false, strings and arrays of numbers.
#pragma once

#include <string>

#include "sim_host/compare/metric_table.hpp"

namespace auv::sim {

// Throws std::runtime_error("<path>: ...") if the file is missing or malformed.
SchemeRow read_summary_row(const std::string& path);

}  // namespace auv::sim
