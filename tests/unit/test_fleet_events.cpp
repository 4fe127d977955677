// Fleet changes ([[fleet_event]]): a lost vehicle leaves its listeners' costs after
// neighbour_timeout, a listener left with no neighbour tracks the leader alone and says so in
// its status, a rejoining vehicle is taken back without a restart of the others and
// re-converges; bad events are refused naming the field.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/app/vehicle_app.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scenario_variant.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kScenario =
    std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/fleet_lost_rejoin.toml";

// The shipped scenario with `from` replaced by `to`, written to a temporary file.
std::string variant(const std::string& from, const std::string& to, const std::string& tag) {
  return auv::test::scenario_variant(kScenario, from, to, "fleet_" + tag);
}

void require_refused(const std::string& file, const std::string& field) {
  try {
    (void)load_scenario(file);
    FAIL("accepted: " << file);
  } catch (const ScenarioError& e) {
    INFO(e.what());
    REQUIRE(std::string(e.what()).find("'" + field + "'") != std::string::npos);
  }
}

}  // namespace

TEST_CASE("fleet events load, who is in the fleet when") {
  const Scenario s = load_scenario(kScenario);
  REQUIRE(s.fleet_events.size() == 3);
  REQUIRE(in_fleet(s.fleet_events, 2, 59.9));
  REQUIRE_FALSE(in_fleet(s.fleet_events, 2, 60.0));
  REQUIRE_FALSE(in_fleet(s.fleet_events, 2, 199.0));
  REQUIRE(in_fleet(s.fleet_events, 1, 79.9));
  REQUIRE_FALSE(in_fleet(s.fleet_events, 1, 100.0));
  REQUIRE(in_fleet(s.fleet_events, 1, 120.0));
  REQUIRE(in_fleet(s.fleet_events, 0, 100.0));
  // A first event "joins": out of the fleet from the start (a late joiner).
  FleetEvent join;
  join.kind = FleetEventKind::kJoins;
  join.at = 10.0;
  const std::vector<FleetEvent> late{join};
  REQUIRE_FALSE(in_fleet(late, 0, 0.0));
  REQUIRE(in_fleet(late, 0, 10.0));
  const std::vector<FaultSpec> off = absence_faults(late, 1, 50.0);
  REQUIRE(off.size() == 1);
  REQUIRE(off[0].start == 0.0);
  REQUIRE(off[0].end == 10.0);
}

TEST_CASE("a bad fleet event is refused naming the field") {
  require_refused(variant("kind = \"lost\"\nvehicle = 3", "kind = \"gone\"\nvehicle = 3", "kind"),
                  "fleet_event[0].kind");
  require_refused(variant("vehicle = 3\nat = 60.0", "vehicle = 5\nat = 60.0", "vehicle"),
                  "fleet_event[0].vehicle");
  require_refused(variant("at = 60.0", "at = 250.0", "at_end"), "fleet_event[0].at");
  // Not in time order for vehicle 2: joins before it was lost.
  require_refused(variant("at = 120.0", "at = 70.0", "order"), "fleet_event[2].at");
  // Two "lost" in a row.
  require_refused(variant("kind = \"joins\"", "kind = \"lost\"", "twice"), "fleet_event[2].kind");
  require_refused(variant("[134.0, 8.0, -6.0,", "[134.0, 8.0, -600.0,", "depth"),
                  "fleet_event[2].pose");
  require_refused(variant("[134.0, 8.0, -6.0, 0.0, 0.0]", "[134.0, 8.0, -6.0, 0.0]", "pose5"),
                  "fleet_event[2].pose");
  require_refused(variant("vehicle = 3\nat = 60.0",
                          "vehicle = 3\nat = 60.0\npose = [0.0, 0.0, "
                          "-6.0, 0.0, 0.0]",
                          "pose_on_lost"),
                  "fleet_event[0].pose");
}

TEST_CASE(
    "a vehicle lost and one rejoining over the CAN SIL: dropped within neighbour_timeout + one "
    "step, leader-only reported, taken back and re-converged, no NaN, no box left") {
  Scenario s = load_scenario(kScenario);
  s.scheme = "hierarchical_dlmpc";
  validate_scenario(s);
  std::vector<VehicleApp> apps;
  InProcessHooks hooks;
  hooks.apps_out = &apps;
  const CanSilResult r = run_can_sil_inprocess(s, CanSilOptions{}, hooks);
  const double h = s.control_period;
  const double timeout = 5 * h;  // the vehicles' neighbour_timeout (vehicle_file.cpp)
  // Bits of ControllerStatus.neighbours_lost: the k-th in-neighbour in ascending index.
  // AUV 2 (index 1) hears AUV 1 and 3: AUV 3 is bit 1. AUV 4 hears AUV 3 only: bit 0.
  // AUV 1 hears AUV 2 and 4: AUV 2 is bit 0.
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    const double t = r.log.t[k];
    INFO("t = " << t);
    const ControllerStatusMsg& v2 = r.status[k][1];
    const ControllerStatusMsg& v4 = r.status[k][3];
    const ControllerStatusMsg& v1 = r.status[k][0];
    if (t > 5.0 && t < 60.0 - 1e-9) {
      REQUIRE(v2.neighbours_lost == 0);
      REQUIRE(v4.neighbours_lost == 0);
    }
    if (t >= 60.0 + timeout + h - 1e-9 && t < 80.0 - 1e-9) REQUIRE(v2.neighbours_lost == 2u);
    if (t >= 60.0 + timeout + h - 1e-9) {
      // AUV 4 is left with no neighbour: it keeps running its scheme on the leader alone.
      REQUIRE(v4.neighbours_lost == 1u);
      REQUIRE(v4.mode == VehicleMode::kRun);
    }
    if (t > 5.0 && t < 80.0 - 1e-9) REQUIRE(v1.neighbours_lost == 0);
    if (t >= 80.0 + timeout + h - 1e-9 && t < 120.0 - 1e-9) REQUIRE(v1.neighbours_lost == 1u);
    // Back in: AUV 2's navigation resumes at 120 s, it leaves safe mode after recovery_hold
    // (0.5 s), broadcasts at that step and is heard at the next.
    if (t >= 120.0 + 0.5 + 2 * h + 1e-9) {
      REQUIRE(v1.neighbours_lost == 0);
      REQUIRE(r.status[k][1].mode == VehicleMode::kRun);
    }
    REQUIRE(r.status[k][0].mode == VehicleMode::kRun);
  }
  REQUIRE(apps[0].counters().neighbour_drops == 1);
  REQUIRE(apps[0].counters().neighbour_rejoins == 1);
  REQUIRE(apps[3].counters().neighbour_drops == 1);
  REQUIRE(apps[3].counters().neighbour_rejoins == 0);
  // Leader-only from the drop to the end (and possibly the first steps, before any broadcast).
  const double leader_only_from = 60.0 + timeout + h;
  REQUIRE(apps[3].counters().leader_only_steps >=
          static_cast<std::uint32_t>(std::floor((s.duration - leader_only_from) / h)));

  // The rejoining vehicle re-converges to its slot: within 0.2 m from 120 s + 40 s on.
  double worst_after = 0;
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    if (r.log.t[k] >= 160.0 - 1e-9) {
      worst_after = std::max(worst_after, r.log.steps[k][1].position_error);
    }
    for (std::size_t i = 0; i < 4; ++i) {
      const VehicleSample& v = r.log.steps[k][i];
      REQUIRE(v.present == in_fleet(s.fleet_events, i, r.log.t[k]));
      REQUIRE(v.tau_cmd.allFinite());
    }
  }
  INFO("AUV 2's largest position error after 160 s: " << worst_after);
  REQUIRE(worst_after < 0.2);
  const Summary sum = summarize(r.log);
  REQUIRE(sum.force_violations == 0);
  REQUIRE(sum.state_violations == 0);
  REQUIRE(r.log.plant_rate.force_steps == 0);
  REQUIRE(r.log.plant_rate.velocity_steps == 0);
  REQUIRE(r.log.plant_rate.state_steps == 0);
  REQUIRE(sum.controller_faults == 0);
}

TEST_CASE("the in-process run of the lost/rejoin scenario: the rejoining vehicle re-converges") {
  Scenario s = load_scenario(kScenario);
  s.scheme = "hierarchical_dlmpc";
  validate_scenario(s);
  const RunLog log = run_sil(s, RunOptions{});
  double worst_after = 0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    if (log.t[k] >= 160.0 - 1e-9)
      worst_after = std::max(worst_after, log.steps[k][1].position_error);
    for (const VehicleSample& v : log.steps[k]) REQUIRE(v.tau_cmd.allFinite());
  }
  INFO("AUV 2's largest position error after 160 s: " << worst_after);
  REQUIRE(worst_after < 0.2);
  REQUIRE(log.plant_rate.force_steps == 0);
  REQUIRE(log.plant_rate.velocity_steps == 0);
  REQUIRE(log.plant_rate.state_steps == 0);
}

TEST_CASE(
    "lost and rejoining: the in-process SIL and the CAN SIL write the same run.csv byte for byte, "
    "the rejoining vehicle in safe mode for recovery_hold") {
  // 125 s: AUV 3 lost at 60 s, AUV 2 lost at 80 s and back at 120 s, then its recovery hold and
  // its first broadcast. Both transports run the same VehicleApp, so its safe mode while its
  // navigation is missing and its recovery hold after the rejoin are in both runs.
  for (const char* scheme : {"hierarchical_dlmpc", "backstepping"}) {
    INFO(scheme);
    Scenario s = load_scenario(kScenario);
    s.scheme = scheme;
    s.duration = 125.0;
    validate_scenario(s);
    const RunLog in_process = run_sil(s);
    const RunLog over_can = run_can_sil_inprocess(s, CanSilOptions{}).log;
    const fs::path a = auv::test::scratch_file(std::string("rejoin_sil_") + scheme + ".csv");
    const fs::path b = auv::test::scratch_file(std::string("rejoin_can_") + scheme + ".csv");
    REQUIRE(write_run_csv(a.string(), in_process));
    REQUIRE(write_run_csv(b.string(), over_can));
    const std::string bytes = auv::test::slurp(a);
    REQUIRE(bytes.size() > 1000);
    REQUIRE(bytes == auv::test::slurp(b));
    fs::remove(a);
    fs::remove(b);
    // AUV 2: its navigation stops at 80 s; nav_timeout (0.1 s) later it is in safe mode (zero
    // command); it is back at 120 s and commands again after recovery_hold (0.5 s) of fresh
    // navigation. (Its thrusters get nothing while it is out: the silent interface.)
    const double h = s.control_period, hold = 0.5, nav_timeout = 0.1;
    bool commanded_after = false;
    for (std::size_t k = 0; k < in_process.t.size(); ++k) {
      const double t = in_process.t[k];
      INFO("t = " << t);
      const VehicleSample& v = in_process.steps[k][1];
      if (t >= 80.0 + nav_timeout - 1e-9 && t < 120.0 + hold - 1e-9) REQUIRE(v.tau_cmd.isZero(0.0));
      if (t >= 120.0 + hold - 1e-9 && t < 120.0 + hold + h / 2) {
        REQUIRE_FALSE(v.tau_cmd.isZero(0.0));
        commanded_after = true;
      }
    }
    REQUIRE(commanded_after);
  }
}
