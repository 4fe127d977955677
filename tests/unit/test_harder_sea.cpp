// The harder sea's ingredients: the ocean current in the plant and the optional scenario
// tables [current] and [astasmc] (strict keys, documented defaults).
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim_host/plant/plant.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";
const std::string kHarder = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/harder_sea.toml";

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// paper.toml plus `extra` appended (new tables only), written to a scratch file.
std::string paper_plus(const std::string& name, const std::string& extra) {
  const fs::path p = auv::test::scratch_file("harder_" + name + ".toml");
  std::ofstream(p) << slurp(kPaper) << "\n" << extra;
  return p.string();
}

Model5d nominal_d() {
  return make_model<double>((Vec5d() << 215, 265, 265, 80, 80).finished(),
                            (Vec5d() << 70, 100, 100, 50, 50).finished(),
                            (Vec5d() << 100, 200, 200, 100, 100).finished(), 0.0);
}

}  // namespace

TEST_CASE("A constant current carries an unpowered vehicle at the current's velocity") {
  // With tau = 0, no disturbance and no restoring moment, D(nu - nu_c)(nu - nu_c) is the only
  // force, so nu -> nu_c: the vehicle drifts with the water. The heading is held (no yaw
  // moment arises: C(nu) nu's yaw term (m22 - m11) u v vanishes only if u v = 0, so the
  // current is set along the body x axis of a vehicle heading 0.3 rad).
  PlantSpec spec;
  spec.model = nominal_d();
  const double psi = 0.3, speed = 0.4;
  spec.current.mean << speed * std::cos(psi), speed * std::sin(psi), 0.0;
  PlantState x0;
  x0.eta << 0, 0, -5, 0, psi;
  Plant plant(spec, x0);
  for (int k = 0; k < 60000; ++k) plant.step(0.01 * k, 0.01, Vec5d::Zero());  // 600 s
  // Surge relaxes with time constant m11 / X_u = 3.1 s: after 600 s it is exact to rounding.
  REQUIRE(plant.state().nu[0] == Approx(speed).margin(1e-9));
  REQUIRE(std::fabs(plant.state().nu[1]) < 1e-9);
  const Vec5d eta_dot = kinematics_J(plant.state().eta) * plant.state().nu;
  REQUIRE(eta_dot[0] == Approx(spec.current.mean[0]).margin(1e-9));
  REQUIRE(eta_dot[1] == Approx(spec.current.mean[1]).margin(1e-9));
}

TEST_CASE("Without a [current] table the plant is unchanged (paper sea)") {
  const Scenario s = load_scenario(kPaper);
  REQUIRE_FALSE(s.current.active());
  PlantSpec with = plant_spec(s, 0);
  PlantSpec zero = with;
  zero.current = CurrentSpec{};
  PlantState x;
  x.eta << 1, 2, -3, 0.1, 0.5;
  x.nu << 0.8, -0.2, 0.1, 0.01, 0.05;
  PlantState a, b;
  Plant(with, x).derivative(3.0, x, Vec5d::Constant(10), &a);
  Plant(zero, x).derivative(3.0, x, Vec5d::Constant(10), &b);
  REQUIRE((a.nu - b.nu).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("harder_sea.toml: current in 0.3..0.5 m/s, 20 % uncertainty, noise, lower thrust") {
  const Scenario s = load_scenario(kHarder);
  REQUIRE(s.current.active());
  for (int k = 0; k <= 600; ++k) {
    const double v = s.current.velocity(0.5 * k).norm();
    REQUIRE(v >= 0.3);
    REQUIRE(v <= 0.5);
  }
  REQUIRE(s.random_uncertainty == 0.2);
  REQUIRE(s.eta_noise.minCoeff() > 0);
  REQUIRE(s.nu_noise.minCoeff() > 0);
  REQUIRE(s.tau_max.maxCoeff() < 500);
  // The plant of each vehicle really is perturbed within +-20 % of 0.85 x nominal.
  const PlantSpec p = plant_spec(s, 2);
  for (int k = 0; k < 5; ++k) {
    const double f = p.model.mass[k] / (0.85 * s.mass[k]);
    REQUIRE(f >= 0.8);
    REQUIRE(f <= 1.2);
  }
  REQUIRE(p.current.mean == s.current.mean);
}

TEST_CASE("[current] and [astasmc] are strict: unknown keys and bad values name the field") {
  REQUIRE_THROWS_WITH(load_scenario(paper_plus("speed", "[current]\nspeed = 0.4\n")),
                      Catch::Contains("field 'current.speed': unknown field"));
  REQUIRE_THROWS_WITH(load_scenario(paper_plus("mean2", "[current]\nmean = [0.4, 0.1]\n")),
                      Catch::Contains("field 'current.mean': expected an array of 3 numbers"));
  REQUIRE_THROWS_WITH(load_scenario(paper_plus("period", "[current]\nperiod = 0\n")),
                      Catch::Contains("field 'current.period': expected a positive number"));
  REQUIRE_THROWS_WITH(load_scenario(paper_plus("gain", "[astasmc]\nkappa = 1.0\n")),
                      Catch::Contains("field 'astasmc.kappa': unknown field"));
  REQUIRE_THROWS_WITH(
      load_scenario(paper_plus("order", "[astasmc]\nalpha_max = [0.1, 2, 2, 1, 1]\n")),
      Catch::Contains("field 'astasmc.alpha_init'"));
  // A valid override reaches the controller configuration.
  const Scenario s = load_scenario(paper_plus("ok", "[astasmc]\nlambda = [1, 1, 1, 2, 2]\n"));
  REQUIRE(controller_config(s, 0).astasmc.lambda[0] == R(1));
  REQUIRE(controller_config(s, 0).astasmc.epsilon == astasmc_gains_default().epsilon);
}
