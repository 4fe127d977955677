// The vehicle files the simulator writes for its firmware processes (sim_host/can_sil/
// vehicle_file.hpp): for every shipped scenario and scheme, the configuration the firmware reads
// back from the text is the one run_sil() builds in memory.
#include <catch2/catch.hpp>
#include <string>

#include "firmware/control/scheme.hpp"
#include "sim_host/can_sil/vehicle_file.hpp"
#include "sim_host/runner/sil_runner.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

std::string scenario(const char* name) {
  return std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/" + name;
}

}  // namespace

TEST_CASE("vehicle files: every scenario and scheme reads back as the in-memory configuration") {
  for (const char* name : {"paper.toml", "paper_dlmpc.toml", "harder_sea.toml"}) {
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
          REQUIRE(got.reference.angular_rate == want.reference.angular_rate);
          REQUIRE(got.reference.radius == want.reference.radius);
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
