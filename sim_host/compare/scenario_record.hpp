// The scenario file a results folder keeps (scenario.toml): the file as given, or, when the
// command line overrode its duration or seed, the file with those values in [scenario] and a
// header naming the overrides (each replaced line kept as a comment), so that running the kept
// file repeats the run.
#pragma once

#include <string>

namespace auv::sim {

struct ScenarioOverrides {
  double duration = -1;  // > 0: --duration given
  long long seed = -1;   // >= 0: --seed given
  bool any() const { return duration > 0 || seed >= 0; }
  // The flags as given ("--duration 20 --seed 7"; empty without overrides).
  std::string flags() const;
};

// Writes the record of `scenario_path` to `out_path`. False if either file fails (the caller
// reports it).
bool write_scenario_record(const std::string& scenario_path, const ScenarioOverrides& o,
                           const std::string& out_path);

}  // namespace auv::sim
