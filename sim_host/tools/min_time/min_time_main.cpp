// auv_min_time: the in-box limit of a scenario (min_time.hpp), per vehicle.
//   auv_min_time -s sim_host/scenarios/paper.toml [--seed N] [--vehicle I] [--intervals K]
// Prints one line per vehicle: minimum time to enter (and hold) the convergence band, IPOPT's
// status and the re-simulation check; the last line is the fleet's limit (the slowest vehicle).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>

#include "sim_host/scenario/scenario.hpp"
#include "sim_host/tools/min_time/min_time.hpp"

int main(int argc, char** argv) {
  using namespace auv::sim;
  CLI::App app{"auv_min_time: per-vehicle minimum-time OCP (IPOPT) inside the scenario's boxes"};
  std::string path;
  int seed = -1, vehicle = 0;
  MinTimeOptions o;
  app.add_option("-s,--scenario", path, "Scenario file (TOML)")->required();
  app.add_option("--seed", seed, "Override the random seed (plant uncertainty)");
  app.add_option("--vehicle", vehicle, "Only this vehicle (1-based; 0: all)");
  app.add_option("--intervals", o.intervals, "Transit intervals K")->check(CLI::Range(4, 400));
  app.add_option("--substeps", o.substeps, "RK4 steps per interval")->check(CLI::Range(1, 50));
  app.add_option("--hold", o.hold, "Hold window after arrival (s)")->check(CLI::Range(0.1, 100.0));
  app.add_option("--hold-intervals", o.hold_intervals, "Intervals of the hold window")
      ->check(CLI::Range(1, 200));
  app.add_flag("-v,--verbose", o.verbose, "IPOPT's iteration log");
  CLI11_PARSE(app, argc, argv);
  try {
    Scenario s = load_scenario(path);
    if (seed >= 0) s.seed = static_cast<decltype(s.seed)>(seed);
    if (vehicle < 0 || vehicle > static_cast<int>(s.vehicles.size())) {
      std::fprintf(stderr, "auv_min_time: --vehicle: expected 0..%zu, got %d\n", s.vehicles.size(),
                   vehicle);
      return 2;
    }
    std::printf(
        "# %s, seed %d: minimum time into the band (0.2 m / 0.05 rad, held %.1f s), K = %d\n",
        path.c_str(), static_cast<int>(s.seed), o.hold, o.intervals);
    std::printf("%-7s %10s %-12s %12s %12s %12s\n", "vehicle", "t_min (s)", "status", "defect",
                "nu excess", "band excess");
    double worst = 0;
    bool all = true;
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      if (vehicle != 0 && static_cast<int>(i) + 1 != vehicle) continue;
      const MinTimeResult r = solve_min_time(s, i, o);
      const MinTimeCheck c = min_time_check(s, i, r, o);
      std::printf("AUV%-4zu %10.2f %-12s %12.2e %12.2e %12.2e\n", i + 1, r.time, r.status.c_str(),
                  c.state_defect, c.velocity_excess, c.band_excess);
      all = all && r.solved;
      worst = std::max(worst, r.time);
    }
    std::printf("fleet   %10.2f %s\n", worst, all ? "(slowest vehicle)" : "(not all solved)");
    return all ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "auv_min_time: %s\n", e.what());
    return 2;
  }
}
