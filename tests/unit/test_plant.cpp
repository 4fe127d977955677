// The host plant: RK4 order and the energy balance of the unforced, undisturbed vehicle.
#include <catch2/catch.hpp>
#include <cmath>

#include "sim_host/plant/plant.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

PlantSpec smooth_spec(bool quadratic) {
  PlantSpec s;
  Vec5d m, dl, dq;
  m << 215, 265, 265, 80, 80;
  dl << 70, 100, 100, 50, 50;
  dq << 100, 200, 200, 100, 100;
  s.model =
      make_model<double>(m * 0.85, dl * 0.85, quadratic ? Vec5d(dq * 0.85) : Vec5d::Zero(), 36.3);
  s.disturbance = DisturbanceSpec{};  // none
  s.tau_max = Vec5d::Constant(1e9);
  return s;
}

PlantState start() {
  PlantState x;
  x.eta << 1, 2, -3, 0.2, 1.0;
  x.nu << 1.0, 0.4, -0.3, 0.08, 0.2;
  return x;
}

PlantState integrate(const PlantSpec& spec, double dt, double horizon, const Vec5d& tau) {
  Plant p(spec, start());
  const int steps = static_cast<int>(std::lround(horizon / dt));
  for (int k = 0; k < steps; ++k) p.step(k * dt, dt, tau);
  return p.state();
}

double distance(const PlantState& a, const PlantState& b) {
  return std::max((a.eta - b.eta).cwiseAbs().maxCoeff(), (a.nu - b.nu).cwiseAbs().maxCoeff());
}

}  // namespace

TEST_CASE("RK4 global error shrinks as the fourth power of the step") {
  // The integrator's order is a property of smooth right-hand sides; D(nu) = D_l keeps the model
  // C-infinity (|nu| has a kink at 0). A constant force keeps every state moving.
  const PlantSpec spec = smooth_spec(false);
  Vec5d tau;
  tau << 200, -80, 60, 15, 20;
  const double horizon = 8.0;
  const PlantState ref = integrate(spec, 0.1 / 128, horizon, tau);
  double prev = distance(integrate(spec, 0.1, horizon, tau), ref);
  for (double dt : {0.05, 0.025, 0.0125}) {
    const double err = distance(integrate(spec, dt, horizon, tau), ref);
    const double ratio = prev / err;
    // Fourth order: halving dt divides the error by 2^4 = 16 (asymptotically); allow 12..20.
    INFO("dt = " << dt << ", error " << err << ", ratio " << ratio);
    REQUIRE(ratio > 12.0);
    REQUIRE(ratio < 20.0);
    prev = err;
  }
}

TEST_CASE("unforced, undisturbed vehicle: kinetic energy never increases") {
  // dT/dt = nu^T (tau - C nu - D nu) = -nu^T D(nu) nu <= 0 since C is skew-symmetric.
  // Restoring moment off (it exchanges kinetic and potential energy).
  PlantSpec spec = smooth_spec(true);
  spec.model.restoring = 0;
  Plant p(spec, start());
  double energy = p.kinetic_energy();
  REQUIRE(energy > 0);
  for (int k = 0; k < 3000; ++k) {
    p.step(k * 0.01, 0.01, Vec5d::Zero());
    const double e = p.kinetic_energy();
    REQUIRE(e <= energy * (1 + 1e-14));
    energy = e;
  }
  REQUIRE(energy < 1e-3 * 0.5 * start().nu.dot(spec.model.mass.cwiseProduct(start().nu)));
}

TEST_CASE("actuators saturate the commanded force componentwise") {
  PlantSpec spec = smooth_spec(true);
  spec.tau_max = Vec5d::Constant(500);
  Plant p(spec, start());
  Vec5d cmd;
  cmd << 900, -900, 100, -501, 499;
  const Vec5d sat = p.saturate(cmd);
  REQUIRE(sat[0] == 500);
  REQUIRE(sat[1] == -500);
  REQUIRE(sat[2] == 100);
  REQUIRE(sat[3] == -500);
  REQUIRE(sat[4] == 499);
}

TEST_CASE("lumped disturbance of a nominal plant is the external disturbance") {
  // With true = nominal and restoring off, tau_d = M nu' + C nu + D nu - tau = tau_c exactly.
  PlantSpec spec = smooth_spec(true);
  spec.model.restoring = 0;
  spec.disturbance = DisturbanceSpec::paper();
  Plant p(spec, start());
  Vec5d tau;
  tau << 10, 20, 30, 4, 5;
  const Vec5d d = p.lumped_disturbance(spec.model, 3.0, tau);
  const Vec5d expect = spec.disturbance.force(3.0, start().nu);
  REQUIRE((d - expect).cwiseAbs().maxCoeff() < 1e-12);
}
