// First closed loop: the paper scenario under the saturated backstepping laws (14) + (21).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("paper scenario, backstepping: all four AUVs converge, no force beyond 500 N") {
  Scenario s = load_scenario(kPaper);
  s.scheme = "backstepping";
  const RunLog log = run_sil(s);
  const Summary m = summarize(log);
  INFO(format_summary(m, "backstepping"));
  // Converged by the metrics' definition (docs/metrics.md) "well inside" the 300 s run: the
  // straight-line distance at the velocity box bounds the fastest possible convergence at
  // ~12 s (docs/paper_gaps.md); a quarter of the run is a generous upper bound.
  REQUIRE(m.convergence_time >= 0);
  REQUIRE(m.convergence_time < 75.0);
  for (double t : m.vehicle_convergence_time) REQUIRE(t >= 0);
  REQUIRE(m.force_violations == 0);
  REQUIRE(m.controller_faults == 0);
  for (const auto& row : log.steps) {
    for (const VehicleSample& v : row) {
      REQUIRE(v.tau_applied.cwiseAbs().maxCoeff() <= 500.0);
      REQUIRE(v.tau_cmd.cwiseAbs().maxCoeff() <= 500.0);
    }
  }
  // Steady state: the only error sources left are the unobserved lumped disturbance (no
  // observer here) acting through the velocity-loop gain, so the error is small but not zero.
  REQUIRE(m.tracked_mean_error < 0.05);
}

TEST_CASE("same scenario and seed give byte-identical output") {
  Scenario s = load_scenario(kPaper);
  s.duration = 60;
  s.eta_noise = Vec5d::Constant(0.01);  // exercise the seeded noise path too
  const fs::path fa = auv::test::scratch_file("det_a.csv"),
                 fb = auv::test::scratch_file("det_b.csv");
  REQUIRE(write_run_csv(fa.string(), run_sil(s)));
  REQUIRE(write_run_csv(fb.string(), run_sil(s)));
  const std::string a = slurp(fa), b = slurp(fb);
  REQUIRE(a.size() > 100000);
  REQUIRE(a == b);
  s.seed = 2;
  const fs::path fc = auv::test::scratch_file("det_c.csv");
  REQUIRE(write_run_csv(fc.string(), run_sil(s)));
  REQUIRE(slurp(fc) != a);  // and the seed really matters
}

TEST_CASE("the controller's periodic path never touches the heap") {
  const Scenario s = load_scenario(kPaper);
  FormationController c;
  const ControllerConfig cfg = controller_config(s, 0);
  Plant plant(plant_spec(s, 0), PlantState{s.vehicles[0].eta0, s.vehicles[0].nu0});
  {
    test::NoHeapScope guard;
    REQUIRE(c.configure(cfg) == Status::kOk);
  }
  Vec5d tau = Vec5d::Zero();
  for (int k = 0; k < 500; ++k) {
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
    tau = out.command.tau.cast<double>();
    for (int j = 0; j < 10; ++j) plant.step(t + 0.01 * j, 0.01, tau);
  }
  REQUIRE((plant.state().eta.head<3>() - s.vehicles[0].eta0.head<3>()).norm() > 1.0);
}

TEST_CASE("the controller rejects non-finite navigation and reports not-ready without it") {
  const Scenario s = load_scenario(kPaper);
  FormationController c;
  REQUIRE(c.configure(controller_config(s, 1)) == Status::kOk);
  ControlOutput out;
  REQUIRE(c.step(0, &out) == Status::kNotReady);
  NavSolution nav;
  nav.eta[0] = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(c.on_nav(nav) == Status::kNonFinite);
  REQUIRE(c.step(0, &out) == Status::kNotReady);
}

TEST_CASE("fleets of 1 and of the compile-time maximum run and converge") {
  for (std::size_t n : {std::size_t{1}, kMaxVehicles}) {
    Scenario s = load_scenario(kPaper);
    s.duration = 80;
    s.vehicles.resize(n);
    s.adjacency.assign(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; ++i) {
      // A line abreast, 5 m apart, starting 10..20 m off their slots.
      s.vehicles[i].eta0 << 20.0 + i, 10.0 + 5.0 * i, -5.0, 0.0, 1.0;
      s.vehicles[i].nu0.setZero();
      s.vehicles[i].offset << 0.0, 5.0 * i, 0.0, 0.0, 0.0;
      if (n > 1) s.adjacency[i][(i + n - 1) % n] = 1.0;
    }
    validate_scenario(s);
    const Summary m = summarize(run_sil(s));
    INFO("n = " << n << "\n" << format_summary(m, "fleet"));
    REQUIRE(m.vehicles == n);
    REQUIRE(m.convergence_time >= 0);
    REQUIRE(m.force_violations == 0);
  }
}
