// Scheme (b), the conventional single-layer DLMPC [30] on our 5-DOF model: heap-free periodic
// path, the contraction constraint on every step, convergence in the paper scenario.
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;
using namespace auv::sim;

namespace {
const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";
}

TEST_CASE("scheme (b): configure and periodic steps never touch the heap") {
  Scenario s = load_scenario(kPaper);
  s.scheme = "conventional_dlmpc";
  const ControllerConfig cfg = controller_config(s, 0);
  Plant plant(plant_spec(s, 0), PlantState{s.vehicles[0].eta0, s.vehicles[0].nu0});
  FormationController c;
  {
    test::NoHeapScope guard;
    REQUIRE(c.configure(cfg) == Status::kOk);
  }
  REQUIRE(c.conventional_dlmpc() != nullptr);
  REQUIRE(c.dlmpc() == nullptr);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.1 * k;
    NavSolution nav;
    nav.stamp = micros(t);
    nav.eta = plant.state().eta.cast<real_t>();
    nav.nu = plant.state().nu.cast<real_t>();
    ControlOutput out;
    {
      test::NoHeapScope guard;
      REQUIRE(c.on_nav(nav) == Status::kOk);
      REQUIRE(c.step(nav.stamp, &out) == Status::kOk);
      c.on_applied_force(out.command.tau);
    }
    REQUIRE_FALSE(out.diag.mpc_fallback);
    for (int j = 0; j < 10; ++j) plant.step(t + 0.01 * j, 0.01, out.command.tau.cast<double>());
  }
}

TEST_CASE("scheme (b): paper scenario converges, forces in the box, contraction every step") {
  Scenario s = load_scenario(kPaper);
  s.scheme = "conventional_dlmpc";
  const RunLog log = run_sil(s);
  const Summary m = summarize(log);
  INFO(format_summary(m, "conventional_dlmpc"));
  REQUIRE(m.convergence_time >= 0);
  REQUIRE(m.force_violations == 0);
  REQUIRE(m.controller_faults == 0);
  const bool dbl = sizeof(real_t) == 8;
  for (const auto& row : log.steps) {
    for (const VehicleSample& v : row) {
      REQUIRE_FALSE(v.diag.mpc_fallback);
      // (J^-1 s)^T tau_0 <= (J^-1 s)^T tau_bs: the returned first input is projected exactly
      // onto box and halfspace, so this holds to rounding of |a| |tau| (tau <= 500 N).
      const double a_tau = std::fabs(static_cast<double>(v.diag.v_v_rate_bound)) + 500.0;
      REQUIRE(static_cast<double>(v.diag.v_v_rate_cmd) <=
              static_cast<double>(v.diag.v_v_rate_bound) + (dbl ? 1e-9 : 1e-5) * a_tau);
    }
  }
}
