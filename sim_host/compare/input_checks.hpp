// Checks of what a user hands `auv_sil` beyond the scenario file's own validation: the
// scenario path, the command-line overrides (--duration, --seed), the scenario's name where it
// becomes a results folder, and the size of a run (its whole log is held in memory). Each
// check runs before anything is written; a failed one is an exit with kExitBadInput.
#pragma once

#include <cstdint>
#include <string>

#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// Exit codes of auv_sil (also in its --help text and docs/scenario.md).
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;     // bad flag, scenario file or field; nothing written
constexpr int kExitRunFailed = 3;    // a run failed (a controller fault, a seed job)
constexpr int kExitCannotWrite = 4;  // the results could not be written

// The largest run log a run may hold in memory (bytes): 4 GiB.
constexpr double kMaxRunLogBytes = 4.0 * 1024.0 * 1024.0 * 1024.0;

// Each check returns "" when the input is fine, else the message (without "error: ").

// The scenario file exists, is a regular file and can be read.
std::string check_scenario_path(const std::string& path);

// `flag`'s text is a finite number of seconds > 0; stores it in *seconds.
std::string parse_duration_flag(const std::string& flag, const std::string& text, double* seconds);

// `flag`'s text is a decimal integer in [0, 2^63 - 1] (the range a scenario's seed takes).
std::string parse_seed_flag(const std::string& flag, const std::string& text, std::uint64_t* seed);

// The scenario's name is a plain folder name: 1..100 characters from [A-Za-z0-9_.+-], not
// starting with '.' (so neither "", ".", ".." nor any path). Names the file and field.
std::string check_results_name(const Scenario& s);

// Bytes of the log a run of `s` holds in memory (control instants x vehicles).
double run_log_bytes(const Scenario& s);

// The run fits in kMaxRunLogBytes; otherwise says how much it needs and the longest duration
// this scenario may have.
std::string check_run_size(const Scenario& s);

// Every vehicle's controller accepts its configuration under `scheme` (the parameter upload
// a run starts with); otherwise names the scheme, the vehicle and the controller's status.
std::string check_controller_configs(const Scenario& s, const std::string& scheme);

}  // namespace auv::sim
