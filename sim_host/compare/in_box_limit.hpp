// The in-box limit of a scenario as the comparison table uses it: per vehicle, the minimum time
// into the convergence band that any controller could reach inside the same force, velocity and
// state boxes (computed offline by auv_min_time, sim_host/tools/min_time, with IPOPT), stored in
// a limit file beside the scenario: <scenario dir>/limits/<scenario file stem>.csv.
//
// A row of the file is valid for a vehicle of a loaded scenario only if its fingerprint matches:
// a hash of everything the minimum-time problem depends on for that vehicle (true plant after
// the seed's draw, initial pose, moving slot, boxes). Changing the scenario's plant, boxes or
// formation therefore makes the stored limit "unknown" instead of silently wrong; a change of
// controller weights or seed that leaves the plant alone keeps it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// One vehicle's row of a limit file.
struct LimitRow {
  std::string fingerprint;  // limit_fingerprint() of the vehicle, 16 hex digits
  long long seed = 0;       // informative: the seed the row was computed with
  std::size_t vehicle = 0;  // 1-based
  double time = 0;          // s: minimum time into the band (and holding it)
  std::string status;       // IPOPT's status (only "optimal" and "acceptable" rows are used)
  int intervals = 0;        // transit intervals K of the OCP
  double hold = 0;          // s: hold window
  double state_defect = 0;  // re-simulation check (min_time_check)
  double velocity_excess = 0;
  double band_excess = 0;
};

std::string limit_fingerprint(const Scenario& s, std::size_t vehicle);

// "<dir of scenario_path>/limits/<stem>.csv".
std::string limit_file_for(const std::string& scenario_path);

// Reads a limit file; a missing file gives no rows. Throws std::runtime_error naming the file,
// line and field for a malformed one.
std::vector<LimitRow> read_limit_file(const std::string& path);
std::string limit_file_header();
std::string limit_row_csv(const LimitRow& r);

// Per vehicle of s, the stored limit (s), or NaN where the file has no solved row with the
// vehicle's fingerprint.
std::vector<double> vehicle_limits(const Scenario& s, const std::vector<LimitRow>& rows);

}  // namespace auv::sim
