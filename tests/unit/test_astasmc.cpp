// Scheme (c), ASTASMC: the adaptive super-twisting law, the consensus sliding surface, the
// force box and the heap-free core, then the closed loop on a nominal single vehicle.
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/formation_controller.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "firmware/reference/helix.hpp"
#include "sim_host/plant/plant.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;

namespace {

const Model kModel = nominal_model(vehicle_params_set_a());
const Vec5 kTauMax = Vec5::Constant(R(500));
constexpr real_t kH = R(0.1);

AstasmcInput leader_only(const Vec5& eta, const Vec5& nu, const ReferenceSample& ref,
                         const Vec5& offset, const NeighbourSet* none) {
  AstasmcInput in;
  in.eta = eta;
  in.nu = nu;
  in.eta_ir = ref.eta + offset;
  in.eta_r_dot = ref.eta_dot;
  in.eta_r_ddot = ref.eta_ddot;
  in.neighbours = none;
  in.neighbour = nullptr;
  in.neighbour_valid = nullptr;
  return in;
}

}  // namespace

TEST_CASE("ASTASMC default gains are valid and the validator rejects bad ones") {
  AstasmcGains g = astasmc_gains_default();
  REQUIRE(validate(g) == Status::kOk);
  g.alpha_init[0] = g.alpha_max[0] * R(2);
  REQUIRE(validate(g) == Status::kInvalidArgument);
  g = astasmc_gains_default();
  g.lambda[2] = R(0);
  REQUIRE(validate(g) == Status::kInvalidArgument);
}

TEST_CASE("Super-twisting: alpha moves at omega1 sqrt(gamma1/2) and stays in its bounds") {
  const AstasmcGains g = astasmc_gains_default();
  const real_t rate = g.omega1 * std::sqrt(g.gamma1 / R(2));
  SuperTwistingState s;
  s.alpha = g.alpha_init;
  // |sigma| > mu on every axis: alpha grows by h * rate per sample until alpha_max.
  const Vec5 big = Vec5::Constant(R(3));
  for (int k = 0; k < 1000; ++k) {
    const Vec5 before = s.alpha;
    super_twisting_step(g, kH, big, &s);
    for (int a = 0; a < 5; ++a) {
      const real_t expect = std::fmin(before[a] + kH * rate, g.alpha_max[a]);
      REQUIRE(static_cast<double>(s.alpha[a]) ==
              Approx(static_cast<double>(expect)).margin(test::tol(1.0)));
      // v integrates -(beta/2) sign(sigma) = -epsilon alpha, clipped to v_max.
      REQUIRE(std::fabs(s.v[a]) <= g.v_max[a]);
    }
  }
  REQUIRE((s.alpha - g.alpha_max).cwiseAbs().maxCoeff() == R(0));
  REQUIRE((s.v + g.v_max).cwiseAbs().maxCoeff() <= R(1e-6));  // sign(3) > 0: v -> -v_max
  // |sigma| < mu: alpha shrinks to the floor alpha_m.
  for (int k = 0; k < 1000; ++k) super_twisting_step(g, kH, g.mu * R(0.5), &s);
  REQUIRE((s.alpha - g.alpha_min).cwiseAbs().maxCoeff() == R(0));
}

TEST_CASE("Super-twisting: alpha and v stay bounded for arbitrary sigma sequences") {
  const AstasmcGains g = astasmc_gains_default();
  sim::Rng rng(51);
  SuperTwistingState s;
  s.alpha = g.alpha_init;
  Vec5 lo = Vec5::Constant(R(-40)), hi = Vec5::Constant(R(40));
  for (int k = 0; k < 20000; ++k) {
    const Vec5 sigma = test::random_vec5(rng, lo, hi) * (k % 3 == 0 ? R(0.001) : R(1));
    const Vec5 u = super_twisting_step(g, kH, sigma, &s);
    for (int a = 0; a < 5; ++a) {
      REQUIRE(s.alpha[a] >= g.alpha_min[a]);
      REQUIRE(s.alpha[a] <= g.alpha_max[a]);
      REQUIRE(std::fabs(s.v[a]) <= g.v_max[a]);
      // |u| <= alpha_max sqrt|sigma| + v_max: the law itself is bounded by its gains.
      REQUIRE(std::fabs(u[a]) <=
              g.alpha_max[a] * std::sqrt(std::fabs(sigma[a])) + g.v_max[a] + R(1e-4));
    }
  }
}

TEST_CASE("ASTASMC respects the force box and saturates far from the slot") {
  AstasmcLaw law;
  REQUIRE(law.configure(astasmc_gains_default(), kModel, kTauMax, kH) == Status::kOk);
  const HelixParams hp = helix_params_paper();
  NeighbourSet none;
  sim::Rng rng(52);
  bool saw_saturation = false;
  for (int n = 0; n < 2000; ++n) {
    const ReferenceSample ref = helix_reference(hp, static_cast<real_t>(rng.uniform(0, 300)));
    Vec5 eta = test::random_pose(rng);
    eta[kTheta] *= R(0.5);  // |theta| <= 0.6 rad: J stays well conditioned
    const Vec5 nu = test::random_velocity(rng);
    AstasmcOutput out;
    REQUIRE(law.step(leader_only(eta, nu, ref, Vec5::Zero(), &none), &out) == Status::kOk);
    for (int a = 0; a < 5; ++a) REQUIRE(std::fabs(out.tau[a]) <= kTauMax[a]);
    saw_saturation = saw_saturation || out.saturated;
  }
  // Random poses are tens of metres from the slot: sigma ~ 30, the law asks for far more.
  REQUIRE(saw_saturation);
}

TEST_CASE("Consensus error: leader and neighbour terms as in the definition") {
  AstasmcLaw law;
  AstasmcGains g = astasmc_gains_default();
  REQUIRE(law.configure(g, kModel, kTauMax, kH) == Status::kOk);
  const ReferenceSample ref = helix_reference(helix_params_paper(), R(20));
  Vec5 d1, d2;
  d1 << R(0), R(0), R(8), R(0), R(0);
  d2 << R(0), R(-6), R(0), R(0), R(0);
  NeighbourSet ns;
  ns.count = 1;
  ns.index[0] = 1;
  ns.weight[0] = R(1);
  ns.relative[0] = d1 - d2;
  // Vehicle i exactly at its slot, the neighbour displaced by delta from its own slot.
  Vec5 delta;
  delta << R(1.5), R(-0.5), R(0.25), R(0.01), R(-0.02);
  NeighbourState nb;
  nb.eta = ref.eta + d2 + delta;
  nb.eta_dot = ref.eta_dot;
  const bool valid[1] = {true};
  AstasmcInput in =
      leader_only(ref.eta + d1, kinematics_J_inv(Vec5(ref.eta + d1)) * ref.eta_dot, ref, d1, &ns);
  in.neighbour = &nb;
  in.neighbour_valid = valid;
  AstasmcOutput out;
  REQUIRE(law.step(in, &out) == Status::kOk);
  // e = b (eta_i - eta_ir) + a ((eta_i - d1) - (eta_j - d2)) = 0 + (-delta).
  REQUIRE((out.e + delta).cwiseAbs().maxCoeff() <= test::tol(100.0));
  // The velocity is the reference's, so e' = 0 and sigma = Lambda e.
  REQUIRE((out.sigma - g.lambda.cwiseProduct(out.e)).cwiseAbs().maxCoeff() <= test::tol(100.0));
}

TEST_CASE("Neighbour state from a broadcast: nearest sample and its forward difference") {
  TrajectoryBroadcast b;
  b.vehicle_index = 2;
  b.stamp = 1000000;
  b.period = 100000;
  b.length = 11;
  Vec5 p0, rate;
  p0 << R(3), R(4), R(-5), R(0.1), R(3.1);  // psi near pi: the difference must wrap
  rate << R(0.5), R(-0.2), R(0.1), R(0.01), R(0.3);
  for (std::uint8_t k = 0; k < b.length; ++k) {
    Vec5 e = p0 + (R(0.1) * static_cast<real_t>(k)) * rate;
    e[kPsi] = wrap_angle(e[kPsi]);
    b.eta[k] = e;
  }
  // One control step after the broadcast: sample 1 and the constant rate.
  const NeighbourState s = neighbour_state(b, b.stamp + b.period);
  REQUIRE((pose_error(s.eta, b.eta[1])).cwiseAbs().maxCoeff() == R(0));
  REQUIRE((s.eta_dot - rate).cwiseAbs().maxCoeff() <= test::tol(10.0, 1024));
  // Long after the broadcast: the last sample, the backward difference.
  const NeighbourState late = neighbour_state(b, b.stamp + 100 * b.period);
  REQUIRE((late.eta_dot - rate).cwiseAbs().maxCoeff() <= test::tol(10.0, 1024));
}

TEST_CASE("FormationController runs ASTASMC without touching the heap") {
  // The built-in paper configuration of vehicle 2 (receives from vehicle 1), scheme (c).
  ControllerConfig c;
  REQUIRE(paper_controller_config(1, &c) == Status::kOk);
  c.scheme = Scheme::kAstasmc;
  REQUIRE(c.neighbours.count == 1);
  FormationController fc;
  TrajectoryBroadcast b;
  b.vehicle_index = c.neighbours.index[0];
  b.period = 100000;
  b.length = 11;
  NavSolution nav;
  nav.eta = paper_initial_pose(1);
  ControlOutput out;
  Status st[5];
  {
    // Statuses are checked after the scope: Catch's reporting allocates.
    test::NoHeapScope guard;
    st[0] = fc.configure(c);
    st[1] = fc.on_nav(nav);
    st[2] = fc.step(0, &out);  // no broadcast yet: leader term only
    st[3] = fc.on_trajectory(b);
    st[4] = fc.step(100000, &out);
  }
  for (Status s : st) REQUIRE(s == Status::kOk);
  REQUIRE(out.diag.scheme == Scheme::kAstasmc);
  for (int a = 0; a < 5; ++a) REQUIRE(std::fabs(out.command.tau[a]) <= c.limits.tau_max[a]);
}

TEST_CASE("Nominal single vehicle: sigma reaches its sliding band and the slot is tracked") {
  // The plant is the controller's own nominal model with no disturbance, so the only gap
  // between sigma' and the super-twisting term is the zero-order hold over h.
  const AstasmcGains g = astasmc_gains_default();
  AstasmcLaw law;
  REQUIRE(law.configure(g, kModel, kTauMax, kH) == Status::kOk);
  sim::PlantSpec spec;
  spec.model = make_model<double>(kModel.mass.cast<double>(), kModel.d_lin.cast<double>(),
                                  kModel.d_quad.cast<double>(), 0.0);
  const HelixParams hp = helix_params_paper();
  const ReferenceSample r0 = helix_reference(hp, R(0));
  sim::PlantState x0;
  Vec5 start_error;
  start_error << R(3), R(-2), R(1.5), R(0.05), R(0.3);
  x0.eta = (r0.eta + start_error).cast<double>();
  sim::Plant plant(spec, x0);
  NeighbourSet none;
  double max_sigma_late[5] = {0, 0, 0, 0, 0};
  double max_error_late = 0;
  for (int k = 0; k <= 1200; ++k) {  // 120 s
    const real_t t = kH * static_cast<real_t>(k);
    const ReferenceSample ref = helix_reference(hp, t);
    AstasmcOutput out;
    const Vec5 eta = plant.state().eta.cast<real_t>();
    const Vec5 nu = plant.state().nu.cast<real_t>();
    REQUIRE(law.step(leader_only(eta, nu, ref, Vec5::Zero(), &none), &out) == Status::kOk);
    if (t >= R(60)) {
      for (int a = 0; a < 5; ++a) {
        max_sigma_late[a] =
            std::fmax(max_sigma_late[a], std::fabs(static_cast<double>(out.sigma[a])));
      }
      max_error_late =
          std::fmax(max_error_late, static_cast<double>(pose_error(eta, ref.eta).head<3>().norm()));
    }
    for (int j = 0; j < 10; ++j) {
      plant.step(static_cast<double>(t) + 0.01 * j, 0.01, out.tau.cast<double>());
    }
  }
  // Discrete super-twisting with sample h: one sample moves sigma by h alpha |sigma|^1/2 + h |v|,
  // so the sampled band is |sigma| <~ (h alpha_max)^2 + h v_max; the adaptation holds alpha
  // where |sigma| crosses mu. Bound: mu + (h alpha_max)^2 + h v_max per DOF.
  for (int a = 0; a < 5; ++a) {
    const double h = static_cast<double>(kH);
    const double bound = static_cast<double>(g.mu[a]) +
                         std::pow(h * static_cast<double>(g.alpha_max[a]), 2) +
                         h * static_cast<double>(g.v_max[a]);
    INFO("axis " << a << " max |sigma| after 60 s " << max_sigma_late[a] << " bound " << bound);
    REQUIRE(max_sigma_late[a] <= bound);
  }
  // On the surface e' = -Lambda e: |e| <= |sigma| / lambda. Position: sqrt(3) of the per-axis
  // bound.
  const double h = static_cast<double>(kH);
  const double e_bound =
      std::sqrt(3.0) *
      (static_cast<double>(g.mu[0]) + std::pow(h * static_cast<double>(g.alpha_max[0]), 2) +
       h * static_cast<double>(g.v_max[0])) /
      static_cast<double>(g.lambda[0]);
  REQUIRE(max_error_late <= e_bound);
}
