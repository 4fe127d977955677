// The vehicle files the simulator writes for its firmware processes (sim_host/can_sil/
// vehicle_file.hpp): for every shipped scenario and scheme, the configuration the firmware reads
// back from the text is the one run_sil() builds in memory.
#include <catch2/catch.hpp>
#include <string>

#include "firmware/control/scheme.hpp"
#include "firmware/reference/path.hpp"
#include "sim_host/can_sil/vehicle_file.hpp"
#include "sim_host/runner/mission_upload.hpp"
#include "sim_host/runner/sil_runner.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

std::string scenario(const char* name) {
  return std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/" + name;
}

}  // namespace

TEST_CASE("vehicle files: every scenario and scheme reads back as the in-memory configuration") {
  for (const char* name :
       {"paper.toml", "paper_dlmpc.toml", "harder_sea.toml", "lawnmower4.toml"}) {
    Scenario s = load_scenario(scenario(name));
    for (Scheme scheme : kAllSchemes) {
      s.scheme = scheme_name(scheme);
      for (can::FrameMode mode : {can::FrameMode::kFd, can::FrameMode::kClassic}) {
        VehicleFileOptions o;
        o.frame_mode = mode;
        for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
          INFO(name << ", " << s.scheme << ", vehicle " << i + 1);
          // The writer itself refuses a text that does not read back exactly; on top of that the
          // fields the text carries are compared here with controller_config().
          const config::VehicleConfig v = vehicle_file_config(s, i, o);
          const ControllerConfig want = controller_config(s, i);
          const ControllerConfig& got = v.app.controller;
          REQUIRE(v.vehicle_number == i + 1);
          REQUIRE(v.fleet_size == s.vehicles.size());
          REQUIRE(v.app.frame_mode == mode);
          REQUIRE(got.scheme == want.scheme);
          REQUIRE(got.reference.kind == want.reference.kind);
          REQUIRE(got.reference.helix.angular_rate == want.reference.helix.angular_rate);
          REQUIRE(got.reference.helix.radius == want.reference.helix.radius);
          const RoutePath& gr = got.reference.route;
          const RoutePath& wr = want.reference.route;
          REQUIRE(gr.count == wr.count);
          REQUIRE(gr.length == wr.length);
          for (std::size_t k = 0; k < wr.count; ++k) {
            REQUIRE(gr.segment[k].k1 == wr.segment[k].k1);
            REQUIRE(gr.segment[k].x0 == wr.segment[k].x0);
            REQUIRE(gr.segment[k].psi0 == wr.segment[k].psi0);
          }
          REQUIRE(gr.law.cruise_speed == wr.law.cruise_speed);
          // The leader's reference the vehicle computes from the file is the simulator's.
          for (real_t t : {R(0), R(37.5), R(200), R(419.9)}) {
            REQUIRE(reference_at(got.reference, t).eta == reference_at(want.reference, t).eta);
          }
          REQUIRE(got.nominal.mass == want.nominal.mass);
          REQUIRE(got.weights.q1 == want.weights.q1);
          REQUIRE(got.weights.r2 == want.weights.r2);
          REQUIRE(got.observer.beta3 == want.observer.beta3);
          REQUIRE(got.observer_kind == want.observer_kind);
          REQUIRE(got.limits.tau_max == want.limits.tau_max);
          REQUIRE(got.limits.z_min == want.limits.z_min);
          REQUIRE(got.offset == want.offset);
          REQUIRE(got.neighbours.count == want.neighbours.count);
          REQUIRE(got.control_period == want.control_period);
          REQUIRE(got.mpc.velocity.max_qp_iterations == want.mpc.velocity.max_qp_iterations);
          REQUIRE(got.astasmc.epsilon == want.astasmc.epsilon);
          REQUIRE(got.conventional.kd == want.conventional.kd);
        }
      }
    }
  }
}

TEST_CASE("vehicle files: the text names the vehicle, the interface and the frame mode") {
  const Scenario s = load_scenario(scenario("paper.toml"));
  VehicleFileOptions o;
  o.frame_mode = can::FrameMode::kClassic;
  o.interface = "can0";
  const std::string t = vehicle_file_text(s, 2, o);
  REQUIRE(t.find("[vehicle]\nnumber = 3\n") != std::string::npos);
  REQUIRE(t.find("interface = \"can0\"\nmode = \"classic\"\nbitrate = 1000000\n") !=
          std::string::npos);
  REQUIRE(t.find("data_bitrate") == std::string::npos);  // classic: one bit rate
  o.interface = "a_name_too_long_for_linux";
  REQUIRE_THROWS(vehicle_file_text(s, 0, o));
  REQUIRE_THROWS(vehicle_file_text(s, 4, o));  // no vehicle 5
}

TEST_CASE("vehicle files: a route is written as [path] and compiled by the vehicle") {
  const Scenario s = load_scenario(scenario("lawnmower4.toml"));
  const std::string t = vehicle_file_text(s, 0, VehicleFileOptions{});
  REQUIRE(t.find("\n[path]\nwaypoints = [[") != std::string::npos);
  REQUIRE(t.find("[reference]") == std::string::npos);  // the helix is not flown
  REQUIRE(vehicle_file_config(s, 0, VehicleFileOptions{}).app.controller.reference.kind ==
          PathKind::kRoute);
  // Formation changes are not carried by a vehicle file: they come with the mission the
  // simulator uploads (tests/unit/test_sil_mission.cpp).
  const Scenario changes = load_scenario(scenario("waypoint_diamond_to_line.toml"));
  REQUIRE(
      vehicle_file_config(changes, 0, VehicleFileOptions{}).app.controller.offset_changes.count ==
      0);
  Mission m;
  REQUIRE(scenario_mission(changes, &m));
  REQUIRE(m.change_count == 1);
}
