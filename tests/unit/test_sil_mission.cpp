// The scenario's mission reaches the firmware by the message path: the simulator uploads the
// route and the formation changes as MissionUpload parts before the first step and waits for
// every vehicle's MissionAck. Over CAN (the firmware in this process, FD and classic) the run
// equals the in-process run_sil() bit for bit, a formation change included; a mission a
// vehicle refuses ends the run with an error naming the vehicle and the reason.
#include <catch2/catch.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/runner/mission_upload.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

// waypoint_diamond_to_line, 40 s, its diamond-to-line change moved to t = 5 s so that the run
// flies part of it.
Scenario short_diamond() {
  Scenario s = load_scenario(std::string(AUV_SOURCE_DIR) +
                             "/sim_host/scenarios/waypoint_diamond_to_line.toml");
  s.duration = 40.0;
  REQUIRE(s.mission.changes.size() == 1);
  s.mission.changes[0].time = 5.0;
  validate_scenario(s);
  return s;
}

void require_identical(const RunLog& a, const RunLog& b) {
  REQUIRE(a.t.size() == b.t.size());
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    for (std::size_t i = 0; i < a.steps[k].size(); ++i) {
      INFO("step " << k << " vehicle " << i + 1);
      REQUIRE(a.steps[k][i].eta == b.steps[k][i].eta);
      REQUIRE(a.steps[k][i].tau_applied == b.steps[k][i].tau_applied);
    }
  }
}

std::string error_of(const std::function<void()>& run) {
  try {
    run();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("SIL mission: the vehicles boot without the scenario's mission and get it by upload") {
  const Scenario s = short_diamond();
  const std::vector<MissionUploadPart> parts = scenario_upload(s);
  REQUIRE(parts.size() > 1);
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    const ControllerConfig boot = boot_config(s, controller_config(s, i));
    REQUIRE(boot.reference.kind == PathKind::kHelix);
    REQUIRE(boot.offset_changes.count == 0);
  }
  const RunLog reference = run_sil(s);
  for (can::FrameMode mode : {can::FrameMode::kFd, can::FrameMode::kClassic}) {
    CanSilOptions opt;
    opt.frame_mode = mode;
    std::vector<VehicleApp> apps;
    InProcessHooks hooks;
    hooks.apps_out = &apps;
    const CanSilResult r = run_can_sil_inprocess(s, opt, hooks);
    require_identical(reference, r.log);
    REQUIRE(r.sim_drops.total() == 0);
    REQUIRE(apps.size() == s.vehicles.size());
    for (const VehicleApp& a : apps) {
      REQUIRE(a.counters().mission.accepted == 1);
      REQUIRE(a.counters().mission.swaps == 1);
      REQUIRE(a.counters().mission.parts == parts.size());
      REQUIRE(a.controller().config().reference.kind == PathKind::kRoute);
      REQUIRE(a.controller().config().offset_changes.count == 1);
    }
  }
}

TEST_CASE("SIL mission: a mission the vehicles refuse ends the run naming the vehicle and reason") {
  Scenario s = short_diamond();
  // The upload says 1.7 m/s, above 0.8 x the 2 m/s surge box (the scenario's own path, built at
  // load time, stays valid: only the mission sent is infeasible).
  s.mission.route.law.cruise_speed = R(1.7);
  const std::string in_process = error_of([&] { (void)run_sil(s); });
  INFO(in_process);
  REQUIRE(in_process.find("vehicle 1 refused the scenario's mission 1") != std::string::npos);
  REQUIRE(in_process.find(to_string(PathStatus::kSpeedAboveBox)) != std::string::npos);
}

TEST_CASE(
    "SIL mission: over CAN an upload with one bit flipped is refused, vehicle and reason named") {
  const Scenario s = short_diamond();
  CanSilOptions opt;
  opt.alter_upload = [](std::vector<MissionUploadPart>* parts) {
    REQUIRE(parts->size() > 2);
    (*parts)[1].data[7] = static_cast<std::uint8_t>((*parts)[1].data[7] ^ 0x04);
  };
  const std::string over_can = error_of([&] { (void)run_can_sil_inprocess(s, opt); });
  INFO(over_can);
  REQUIRE(over_can.find("vehicle 1 refused the scenario's mission 1: " +
                        std::string(to_string(MissionReason::kCrc))) != std::string::npos);
}
