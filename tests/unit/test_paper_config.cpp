// The firmware's built-in paper configuration equals the one built from paper.toml, so the
// bare-metal self-test and the SIL run the same vehicle.
#include <catch2/catch.hpp>

#include "firmware/control/paper_config.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

using namespace auv;

TEST_CASE("paper_controller_config matches sim_host/scenarios/paper.toml") {
  const sim::Scenario s =
      sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  for (std::uint8_t i = 0; i < kPaperVehicleCount; ++i) {
    ControllerConfig a;
    REQUIRE(paper_controller_config(i, &a) == Status::kOk);
    const ControllerConfig b = sim::controller_config(s, i);
    REQUIRE(a.vehicle_index == b.vehicle_index);
    REQUIRE(a.offset == b.offset);
    REQUIRE(paper_initial_pose(i) == s.vehicles[i].eta0.cast<real_t>());
    REQUIRE(a.neighbours.count == b.neighbours.count);
    for (std::uint8_t k = 0; k < a.neighbours.count; ++k) {
      REQUIRE(a.neighbours.index[k] == b.neighbours.index[k]);
      REQUIRE(a.neighbours.relative[k] == b.neighbours.relative[k]);
    }
    REQUIRE(a.nominal.mass == b.nominal.mass);
    REQUIRE(a.nominal.linear_damping == b.nominal.linear_damping);
    REQUIRE(a.nominal.quadratic_damping == b.nominal.quadratic_damping);
    REQUIRE(a.gains.kp == b.gains.kp);
    REQUIRE(a.gains.kv == b.gains.kv);
    REQUIRE(a.weights.q1 == b.weights.q1);
    REQUIRE(a.weights.qij == b.weights.qij);
    REQUIRE(a.weights.r2 == b.weights.r2);
    REQUIRE(a.limits.nu_max == b.limits.nu_max);
    REQUIRE(a.limits.tau_max == b.limits.tau_max);
    REQUIRE(a.limits.theta_max == b.limits.theta_max);
    REQUIRE(a.observer.beta3 == b.observer.beta3);
    REQUIRE(a.control_period == b.control_period);
    REQUIRE(a.nav_period == b.nav_period);
    REQUIRE(a.horizon == b.horizon);
    REQUIRE(static_cast<double>(a.reference.helix.angular_rate) ==
            Approx(static_cast<double>(b.reference.helix.angular_rate)));
  }
  ControllerConfig c;
  REQUIRE(paper_controller_config(4, &c) == Status::kInvalidArgument);
}
