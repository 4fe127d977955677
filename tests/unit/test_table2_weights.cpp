// The documented row of Table 2's DLMPC weights (sim_host/scenarios/paper_table2_weights.toml):
// on vehicle set A scheme (a) with those weights literally does not converge (docs/solver.md,
// "Weights": Q1/R1 = 1e5 makes the position layer dead-beat while Q2/R2 = 1e3 against 215 kg
// and 80 kg m^2 leaves the velocity layer far slower than the loop it serves). The row stays in
// the results as measured; if a change makes these weights converge, the row and its
// explanation are stale and this test says so.
#include <catch2/catch.hpp>

#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;

TEST_CASE("Table 2's weights keep scheme (a) out of the band on vehicle set A") {
  Scenario s = load_scenario(auv::test::scenario_path("paper_table2_weights.toml"));
  REQUIRE(s.scheme == "hierarchical_dlmpc");
  s.duration = 150.0;  // the steady window of Table 3 starts at 130 s
  const Summary sum = summarize(run_sil(s));
  INFO(format_summary(sum, "paper_table2_weights"));
  CHECK(sum.convergence_time < 0);
  // Not a slow convergence but a steady error beyond the 0.2 m band, inside every box.
  CHECK(sum.tracked_mean_error > sum.thresholds.position);
  CHECK(sum.force_time_outside == 0);
  CHECK(sum.state_time_outside == 0);
}
