// Hierarchical DLMPC: exact projection, solver optimality and feasibility, start-up
// feasibility of the bounded Lyapunov constraints, warm start, literal-cost offset, closed loop.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/control/backstepping.hpp"
#include "firmware/control/mpc/box_halfspace_projection.hpp"
#include "firmware/control/mpc/gn_sqp.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "tests/support/dlmpc_instances.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;
using PositionSolver = GaussNewtonSqp<test::Dlmpc::PositionProblem>;
using VelocitySolver = GaussNewtonSqp<test::Dlmpc::VelocityProblem>;

namespace {

constexpr bool kDouble = sizeof(real_t) == 8;
// Feasibility promised by the solver: 1e-9 absolute in double, 1e-5 relative in float.
double feas_tol(double scale) {
  return kDouble ? 1e-9 : 1e-5 * (1.0 + scale);
}

// Instances along the paper scenario (scheme (a) weights), recorded once for all tests.
const std::vector<DlmpcInstance>& instances() {
  static const std::vector<DlmpcInstance> v =
      test::record_instances("paper_dlmpc.toml", 60.0, 5, 20.0, 40);
  return v;
}

SolverSettings to_convergence(SolverSettings s) {
  s.max_sqp_iterations = 400;
  s.max_qp_iterations = 20000;
  return s;
}

}  // namespace

TEST_CASE("projection onto box and halfspace is exact (against bisection and sampling)") {
  sim::Rng rng(41);
  int active = 0;
  for (int n = 0; n < 3000; ++n) {
    Vec5 lo, hi, z, a;
    for (int i = 0; i < 5; ++i) {
      const double c = rng.uniform(-2, 2), w = rng.uniform(0.05, 3);
      lo[i] = static_cast<real_t>(c - w);
      hi[i] = static_cast<real_t>(c + w);
      z[i] = static_cast<real_t>(rng.uniform(-6, 6));
      a[i] = rng.uniform(0, 1) < 0.15 ? R(0) : static_cast<real_t>(rng.uniform(-3, 3));
    }
    const real_t bmin = box_min_dot<5>(a, lo, hi);
    const real_t bmax = -box_min_dot<5>(Vec5(-a), lo, hi);
    const real_t b = static_cast<real_t>(
        rng.uniform(static_cast<double>(bmin) - 0.5, static_cast<double>(bmax)));
    BoxHalfspaceProjection<5> p;
    {
      test::NoHeapScope guard;
      p = project_box_halfspace<5>(z, lo, hi, a, b);
    }
    const double scale = static_cast<double>(a.cwiseAbs().sum()) * 6.0;
    for (int i = 0; i < 5; ++i) {
      REQUIRE(p.u[i] >= lo[i]);
      REQUIRE(p.u[i] <= hi[i]);
    }
    if (b < bmin) {
      // Empty intersection: the box point minimising a^T u (the closest to satisfying it).
      REQUIRE_FALSE(p.feasible);
      REQUIRE(static_cast<double>(a.dot(p.u)) ==
              Approx(static_cast<double>(bmin)).margin(feas_tol(scale)));
      continue;
    }
    REQUIRE(p.feasible);
    REQUIRE(static_cast<double>(a.dot(p.u) - b) <= feas_tol(scale));
    // Independent reference: bisection on phi(lambda) = a^T clip(z - lambda a) in long double.
    using LV = Eigen::Matrix<long double, 5, 1>;
    const LV zl = z.cast<long double>(), al = a.cast<long double>();
    const LV lol = lo.cast<long double>(), hil = hi.cast<long double>();
    auto at = [&](long double lam) {
      LV u = zl - lam * al;
      for (int i = 0; i < 5; ++i) u[i] = std::min(std::max(u[i], lol[i]), hil[i]);
      return u;
    };
    LV ref = at(0);
    if (al.dot(ref) > static_cast<long double>(b)) {
      ++active;
      long double l0 = 0, l1 = 1;
      while (al.dot(at(l1)) > static_cast<long double>(b)) l1 *= 2;
      for (int it = 0; it < 200; ++it) {
        const long double m = 0.5L * (l0 + l1);
        (al.dot(at(m)) > static_cast<long double>(b) ? l0 : l1) = m;
      }
      ref = at(l1);
    }
    // The projection is unique; in double both agree to rounding of |z| ~ 6.
    const double err = static_cast<double>((p.u.cast<long double>() - ref).cwiseAbs().maxCoeff());
    REQUIRE(err <= (kDouble ? 1e-9 : 1e-4));
    // And no sampled feasible point is closer to z.
    for (int m = 0; m < 20; ++m) {
      Vec5 y = test::random_vec5(rng, lo, hi);
      if (a.dot(y) > b) continue;
      REQUIRE((y - z).squaredNorm() >= (p.u - z).squaredNorm() - R(kDouble ? 1e-9 : 1e-3));
    }
  }
  REQUIRE(active > 1000);  // the halfspace was active in a large share of the cases
}

TEST_CASE("projection keeps a point that meets an active halfspace to rounding") {
  // Regression: a QP iterate on the hyperplane (a^T z = b to rounding, large cancelling terms)
  // must not be moved to the next breakpoint of phi (seen in scheme (b): 1.5 N -> -500 N).
  sim::Rng rng(43);
  for (int n = 0; n < 2000; ++n) {
    Vec5 lo = Vec5::Constant(R(-500)), hi = Vec5::Constant(R(500)), z, a;
    for (int i = 0; i < 5; ++i) {
      z[i] = static_cast<real_t>(rng.uniform(-400, 400));
      a[i] = static_cast<real_t>(rng.uniform(-1, 1) * std::pow(10.0, rng.uniform(-6, 0)));
    }
    // b a few ulps of sum |a_i z_i| below a^T z: violated only by rounding.
    const real_t floor = std::numeric_limits<real_t>::epsilon() * a.cwiseAbs().dot(z.cwiseAbs());
    const real_t b = a.dot(z) - static_cast<real_t>(rng.uniform(0, 4)) * floor;
    const BoxHalfspaceProjection<5> p = project_box_halfspace<5>(z, lo, hi, a, b);
    REQUIRE(p.feasible);
    // The exact projection moves z by (a^T z - b) / |a|: at most a few ulps of |a| |z| / |a|.
    const double moved = static_cast<double>((p.u - z).cwiseAbs().maxCoeff());
    REQUIRE(moved <= 64 * static_cast<double>(std::numeric_limits<real_t>::epsilon()) *
                         (static_cast<double>(a.cwiseAbs().dot(z.cwiseAbs()) / a.norm()) + 1));
  }
}

TEST_CASE("sincos_near matches libm for the RK4 stage offsets") {
  sim::Rng rng(47);
  for (int n = 0; n < 20000; ++n) {
    const double base = rng.uniform(-3.2, 3.2);
    const double delta = n % 2 == 0 ? rng.uniform(-0.05, 0.05) : rng.uniform(-1, 1);
    real_t s = 0, c = 0;
    sincos_near(static_cast<real_t>(base), std::sin(static_cast<real_t>(base)),
                std::cos(static_cast<real_t>(base)), static_cast<real_t>(delta), &s, &c);
    // Truncation of the series is below 1e-17 for |delta| <= 0.05; the rest is rounding of
    // a few operations on values <= 1.
    const double tol = kDouble ? 1e-15 : 1e-6;
    REQUIRE(std::fabs(static_cast<double>(s) - std::sin(base + delta)) <= tol);
    REQUIRE(std::fabs(static_cast<double>(c) - std::cos(base + delta)) <= tol);
  }
}

// Every entry of a Jacobian outside its declared pattern is exactly zero.
template <class P>
void require_within(const Mat5& j) {
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 5; ++c) {
      if (!P::nz(r, c)) REQUIRE(j(r, c) == R(0));
    }
  }
}

TEST_CASE("RK4 with the fields' sparsity patterns equals the dense chain rule bit for bit") {
  sim::Rng rng(53);
  const Model m = nominal_model(vehicle_params_set_a());
  Vec5 tau_lo, tau_hi;
  tau_lo << R(-500), R(-300), R(-300), R(-100), R(-100);
  tau_hi = -tau_lo;
  // (*out set first: GCC cannot see that a field returning true has written it.)
  const auto kin = [](const Vec5& e, const Vec5& n, Vec5* out, Mat5* fx, Mat5* fu) {
    out->setZero();
    return kinematics_field(e, n, out, fx, fu);
  };
  for (int n = 0; n < 2000; ++n) {
    const Vec5 eta = test::random_pose(rng), nu = test::random_velocity(rng);
    const Vec5 tau = test::random_vec5(rng, tau_lo, tau_hi), tau_d = R(0.1) * tau.reverse();
    const auto dyn = [&](const Vec5& v, const Vec5& t, Vec5* out, Mat5* fx, Mat5* fu) {
      out->setZero();
      return dynamics_field(m, tau_d, v, t, out, fx, fu);
    };
    Vec5 f;
    Mat5 fx, fu;
    REQUIRE(kinematics_field(eta, nu, &f, &fx, &fu));
    require_within<KinematicsSparsity::Fx>(fx);
    require_within<KinematicsSparsity::Fu>(fu);
    REQUIRE(dynamics_field(m, tau_d, nu, tau, &f, &fx, &fu));
    require_within<DynamicsSparsity::Fx>(fx);
    require_within<DynamicsSparsity::Fu>(fu);

    Vec5 xs, xd;
    Mat5 as, bs, ad, bd;
    REQUIRE(rk4_step<5, 5, KinematicsSparsity>(kin, eta, nu, R(0.1), &xs, &as, &bs));
    REQUIRE(rk4_step<5, 5>(kin, eta, nu, R(0.1), &xd, &ad, &bd));
    REQUIRE(std::memcmp(xs.data(), xd.data(), sizeof(xs)) == 0);
    REQUIRE(std::memcmp(as.data(), ad.data(), sizeof(as)) == 0);
    REQUIRE(std::memcmp(bs.data(), bd.data(), sizeof(bs)) == 0);
    REQUIRE(rk4_step<5, 5, DynamicsSparsity>(dyn, nu, tau, R(0.1), &xs, &as, &bs));
    REQUIRE(rk4_step<5, 5>(dyn, nu, tau, R(0.1), &xd, &ad, &bd));
    REQUIRE(std::memcmp(xs.data(), xd.data(), sizeof(xs)) == 0);
    REQUIRE(std::memcmp(as.data(), ad.data(), sizeof(as)) == 0);
    REQUIRE(std::memcmp(bs.data(), bd.data(), sizeof(bs)) == 0);
  }
}

TEST_CASE("bounded Lyapunov constraints are feasible at start-up and make V decrease") {
  // Along the recorded start-up transient: the bounded virtual laws lie in box and halfspace
  // (they satisfy (16') and (23') with equality), and the bounds are negative (V decreases).
  int checked = 0;
  for (const DlmpcInstance& in : instances()) {
    if (in.t > 20.0) continue;
    const OcpData<Dims>& pd = in.position_data;
    const OcpData<Dims>& vd = in.velocity_data;
    // Box and halfspace intersect: the best box point satisfies the halfspace (the velocity
    // layer's first force has its own, admissible box).
    REQUIRE(box_min_dot<5>(pd.a, pd.u0_lo, pd.u0_hi) <= pd.b);
    REQUIRE(box_min_dot<5>(vd.a, vd.u0_lo, vd.u0_hi) <= vd.b + R(kDouble ? 1e-9 : 1e-4));
    ++checked;
  }
  REQUIRE(checked > 100);

  // The paper's unbounded (16) at the paper's initial state: infeasible in the velocity box
  // (the bounded version above is feasible by construction).
  sim::Scenario s = sim::load_scenario(test::scenario_path("paper_dlmpc.toml"));
  const ControllerConfig c = sim::controller_config(s, 0);
  const Vec5 eta = s.vehicles[0].eta0.cast<real_t>();
  const ReferenceSample r = reference_at(c.reference, 0);
  const Vec5 e = pose_error(eta, Vec5(r.eta + c.offset));
  const Vec5 l1e = c.gains.lambda1.cwiseProduct(e);
  const Vec5 a = kinematics_J(eta).transpose() * l1e;
  const real_t b_paper = -l1e.dot(c.gains.kp.cwiseProduct(e)) + l1e.dot(r.eta_dot);
  REQUIRE(box_min_dot<5>(a, Vec5(-c.limits.nu_max), c.limits.nu_max) > b_paper);
  const VirtualVelocity vv = position_virtual_law(eta, Vec5::Zero(), e, r.eta_dot, r.eta_ddot,
                                                  c.gains.kp, c.limits.nu_max);
  REQUIRE(vv.ff_fits);
  REQUIRE(vv.scale > R(0));
  REQUIRE(vv.scale < R(0.1));  // ~30 m errors: the feedback must be scaled by ~1/50
  const real_t b_bounded = -vv.scale * l1e.dot(c.gains.kp.cwiseProduct(e)) + l1e.dot(r.eta_dot);
  REQUIRE(static_cast<double>(a.dot(vv.nu) - b_bounded) <= feas_tol(1e3));
  REQUIRE(-vv.scale * l1e.dot(c.gains.kp.cwiseProduct(e)) < R(0));
}

TEST_CASE("first input is feasible after one iteration from a poor warm start") {
  sim::Rng rng(43);
  int n = 0;
  for (const DlmpcInstance& in : instances()) {
    if (++n % 3 != 0) continue;
    SolverSettings s = in.velocity_settings;
    s.max_sqp_iterations = 1;
    s.max_qp_iterations = 1;
    OcpWorkspace<Dims> w;
    OcpSolution<Dims> sol;
    sol.valid = true;
    sol.lambda = 0;
    for (auto& u : sol.u)
      u = test::random_vec5(rng, Vec5(-3 * in.velocity_data.u_hi), Vec5(3 * in.velocity_data.u_hi));
    SolverStats st;
    {
      test::NoHeapScope guard;
      st = VelocitySolver::solve(in.velocity_problem, in.velocity_data, s, &w, &sol);
    }
    REQUIRE(st.status != SolverStatus::kNumericalFailure);
    const OcpData<Dims>& d = in.velocity_data;
    for (int i = 0; i < 5; ++i) {
      REQUIRE(sol.u[0][i] >= d.u_lo[i]);
      REQUIRE(sol.u[0][i] <= d.u_hi[i]);
    }
    const double scale = static_cast<double>(d.a.cwiseAbs().dot(d.u_hi));
    if (st.status != SolverStatus::kInfeasibleRelaxed) {
      REQUIRE(static_cast<double>(d.a.dot(sol.u[0]) - d.b) <= feas_tol(scale));
    }

    SolverSettings sp = in.position_settings;
    sp.max_sqp_iterations = 1;
    sp.max_qp_iterations = 1;
    OcpSolution<Dims> ps;
    ps.valid = true;
    for (auto& u : ps.u)
      u = test::random_vec5(rng, Vec5(-3 * in.position_data.u_hi), Vec5(3 * in.position_data.u_hi));
    const SolverStats pst =
        PositionSolver::solve(in.position_problem, in.position_data, sp, &w, &ps);
    REQUIRE(pst.status != SolverStatus::kNumericalFailure);
    const OcpData<Dims>& pd = in.position_data;
    const double pscale = static_cast<double>(pd.a.cwiseAbs().dot(pd.u_hi));
    REQUIRE((ps.u[0] - clip_box<5>(ps.u[0], pd.u_lo, pd.u_hi)).cwiseAbs().maxCoeff() == 0);
    if (pst.status != SolverStatus::kInfeasibleRelaxed) {
      REQUIRE(static_cast<double>(pd.a.dot(ps.u[0]) - pd.b) <= feas_tol(pscale));
    }
  }
}

TEST_CASE("non-finite data gives a failure status and no output") {
  const DlmpcInstance& in = instances().front();
  OcpData<Dims> d = in.velocity_data;
  d.x0[2] = std::numeric_limits<real_t>::quiet_NaN();
  OcpWorkspace<Dims> w;
  OcpSolution<Dims> sol = in.velocity_warm;
  const SolverStats st =
      VelocitySolver::solve(in.velocity_problem, d, in.velocity_settings, &w, &sol);
  REQUIRE(st.status == SolverStatus::kNumericalFailure);
  REQUIRE_FALSE(sol.valid);
}

// Local optimality checked independently of the solver's own KKT bookkeeping: no feasible
// perturbation of the returned inputs lowers the NLP cost beyond second-order size.
template <class Solver, class Problem>
void check_kkt(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
               const OcpSolution<Dims>& warm, sim::Rng* rng, int* converged) {
  OcpWorkspace<Dims> w;
  OcpSolution<Dims> sol = warm;
  const SolverStats st = Solver::solve(p, d, to_convergence(s), &w, &sol);
  REQUIRE(st.status != SolverStatus::kNumericalFailure);
  if (st.status != SolverStatus::kConverged) return;
  ++*converged;
  // Stationarity relative to the cost scale (gradient entries ~ cost / input scale).
  const double gscale =
      (1.0 + static_cast<double>(st.cost)) / static_cast<double>(d.u_hi.cwiseAbs().minCoeff());
  REQUIRE(static_cast<double>(st.kkt_stationarity) <= (kDouble ? 1e-6 : 1e-2) * gscale);
  // Complementarity: a positive multiplier only on the boundary of the halfspace (to the
  // feasibility promise scaled by |a| |u|).
  if (st.lambda > R(0)) {
    const double scale = static_cast<double>(d.a.cwiseAbs().dot(d.u_hi.cwiseAbs()));
    REQUIRE(std::fabs(static_cast<double>(d.a.dot(sol.u[0]) - d.b)) <=
            (kDouble ? 1e-9 : 1e-4) * (1.0 + scale));
  }
  // State box (augmented Lagrangian): primal feasibility and complementarity of its
  // multipliers, to the solver's primal-dual tolerance (relative to 1 + |bound|; the largest
  // finite bound here is the depth limit, 100 m).
  const double stol = static_cast<double>(s.state_tol);
  REQUIRE(static_cast<double>(st.state_violation) <= stol * (1.0 + 100.0));
  for (int k = 1; k <= 10; ++k) {
    const auto kk = static_cast<std::size_t>(k - 1);
    const Vec5& lo = k == 1 ? d.x1_lo : d.x_lo;
    const Vec5& hi = k == 1 ? d.x1_hi : d.x_hi;
    for (int i = 0; i < 5; ++i) {
      REQUIRE(sol.y.hi[kk][i] >= R(0));
      REQUIRE(sol.y.lo[kk][i] >= R(0));
      // |P(y + rho g) - y| / rho <= tol: either the multiplier is ~0 or the state is on its
      // bound (the multiplier may be positive only on the boundary).
      const double rho = 2.0 * static_cast<double>(s.state_penalty);
      const double xk = static_cast<double>(sol.x[static_cast<std::size_t>(k)][i]);
      if (std::isfinite(static_cast<double>(hi[i]))) {
        const double b = static_cast<double>(hi[i]);
        REQUIRE(std::min(static_cast<double>(sol.y.hi[kk][i]) / rho, std::fabs(xk - b)) <=
                stol * (1.0 + std::fabs(b)));
      }
      if (std::isfinite(static_cast<double>(lo[i]))) {
        const double b = static_cast<double>(lo[i]);
        REQUIRE(std::min(static_cast<double>(sol.y.lo[kk][i]) / rho, std::fabs(xk - b)) <=
                stol * (1.0 + std::fabs(b)));
      }
    }
  }
  typename OcpDims<5, 5, 10>::XTraj x;
  real_t c0 = 0;
  REQUIRE(Solver::evaluate(p, d, s, sol.u, &x, &c0));
  for (int m = 0; m < 20; ++m) {
    OcpSolution<Dims> trial = sol;
    const real_t eps = R(1e-4);
    for (int k = 0; k < 10; ++k) {
      for (int i = 0; i < 5; ++i) {
        const real_t span = d.u_hi[i] - d.u_lo[i];
        trial.u[k][i] += eps * span * static_cast<real_t>(rng->uniform(-1, 1));
      }
      trial.u[k] = clip_box<5>(trial.u[k], d.u_lo, d.u_hi);
    }
    trial.u[0] = clip_box<5>(trial.u[0], d.u0_lo, d.u0_hi);
    if (d.a.dot(trial.u[0]) > d.b) continue;
    real_t c1 = 0;
    REQUIRE(Solver::evaluate(p, d, s, trial.u, &x, &c1));
    // The state box is a constraint of the NLP: only perturbations that keep it count.
    if (Solver::state_violation(d, x) > R(0)) continue;
    // Second-order size of the change: cost * eps^2 (Hessian ~ cost / span^2).
    REQUIRE(static_cast<double>(c1 - c0) >=
            -(kDouble ? 1e-6 : 1e-2) * (1.0 + static_cast<double>(c0)));
  }
}

TEST_CASE("KKT conditions hold at convergence (both layers, recorded instances)") {
  sim::Rng rng(44);
  int conv_p = 0, conv_v = 0, n = 0;
  for (const DlmpcInstance& in : instances()) {
    if (++n % 4 != 0) continue;
    check_kkt<PositionSolver>(in.position_problem, in.position_data, in.position_settings,
                              in.position_warm, &rng, &conv_p);
    check_kkt<VelocitySolver>(in.velocity_problem, in.velocity_data, in.velocity_settings,
                              in.velocity_warm, &rng, &conv_v);
  }
  const int tried = n / 4;
  REQUIRE(conv_p >= tried * 9 / 10);
  REQUIRE(conv_v >= tried * 9 / 10);
}

TEST_CASE("warm start lowers the iteration count") {
  long warm_it = 0, cold_it = 0, wv = 0, cv = 0;
  for (const DlmpcInstance& in : instances()) {
    if (!in.position_warm.valid) continue;
    OcpWorkspace<Dims> w;
    OcpSolution<Dims> warm = in.velocity_warm, cold;
    cold.valid = false;
    const long a1 = VelocitySolver::solve(in.velocity_problem, in.velocity_data,
                                          to_convergence(in.velocity_settings), &w, &warm)
                        .qp_iterations;
    const long a2 = VelocitySolver::solve(in.velocity_problem, in.velocity_data,
                                          to_convergence(in.velocity_settings), &w, &cold)
                        .qp_iterations;
    warm_it += a1;
    cold_it += a2;
    wv += a1;
    cv += a2;
    OcpSolution<Dims> pw = in.position_warm, pc;
    pc.valid = false;
    warm_it += PositionSolver::solve(in.position_problem, in.position_data,
                                     to_convergence(in.position_settings), &w, &pw)
                   .qp_iterations;
    cold_it += PositionSolver::solve(in.position_problem, in.position_data,
                                     to_convergence(in.position_settings), &w, &pc)
                   .qp_iterations;
  }
  INFO("warm " << warm_it << " cold " << cold_it << " velocity layer warm " << wv << " cold "
               << cv);
  REQUIRE(warm_it < cold_it);
}

TEST_CASE("literal |tau|^2_R input cost leaves a steady velocity offset, offset-free does not") {
  // Velocity layer alone (Lyapunov halfspace switched off: a = 0), nominal model, paper Table 2
  // weights Q2 = 100, R2 = 0.1, reference 0.55 m/s surge. The static optimum of
  // 100 (u - 0.55)^2 + 0.1 ((70 + 100 u) u)^2 is u ~ 0.07 m/s: an offset ~ the speed itself.
  const Model m = nominal_model(vehicle_params_set_a());
  Vec5 ref = Vec5::Zero();
  ref[0] = R(0.55);
  double steady[2];
  for (int literal = 0; literal < 2; ++literal) {
    test::Dlmpc::VelocityProblem p;
    p.h = R(0.1);
    p.model = m;
    p.q2 << R(100), R(100), R(100), R(10), R(10);
    for (auto& r : p.nu_ref) r = ref;
    OcpData<Dims> d;
    for (auto& u : d.u_ref) u = literal ? Vec5(Vec5::Zero()) : Vec5(m.damping(ref));
    d.r = Vec5::Constant(R(0.1));
    d.u_lo = Vec5::Constant(R(-500));
    d.u_hi = Vec5::Constant(R(500));
    d.u0_lo = d.u_lo;
    d.u0_hi = d.u_hi;
    d.x_lo = Vec5::Constant(-std::numeric_limits<real_t>::infinity());
    d.x_hi = Vec5::Constant(std::numeric_limits<real_t>::infinity());
    d.x1_lo = d.x_lo;
    d.x1_hi = d.x_hi;
    d.a = Vec5::Zero();
    d.b = R(1);
    d.x0 = Vec5::Zero();
    OcpWorkspace<Dims> w;
    OcpSolution<Dims> sol;
    for (int k = 0; k < 600; ++k) {  // 60 s closed loop on the nominal model
      VelocitySolver::solve(p, d, to_convergence(SolverSettings{}), &w, &sol);
      Vec5 next = d.x0;
      REQUIRE(p.step(0, d.x0, sol.u[0], &next, nullptr, nullptr));
      d.x0 = next;
      VelocitySolver::shift(&sol);
    }
    steady[literal] = static_cast<double>(d.x0[0]);
  }
  REQUIRE(std::fabs(steady[0] - 0.55) <= (kDouble ? 1e-6 : 1e-3));
  REQUIRE(0.55 - steady[1] > 0.3);
}

TEST_CASE("closed loop: scheme (a) converges in the paper scenario within limits and Lyapunov") {
  sim::Scenario s = sim::load_scenario(test::scenario_path("paper_dlmpc.toml"));
  s.duration = 120.0;
  const sim::RunLog log = sim::run_sil(s);
  const sim::Summary sum = sim::summarize(log);
  REQUIRE(sum.convergence_time > 0);
  REQUIRE(sum.convergence_time < 60.0);
  REQUIRE(sum.force_violations == 0);
  REQUIRE(sum.controller_faults == 0);
  long fallback = 0;
  for (const auto& row : log.steps) {
    for (const auto& v : row) {
      const StepDiagnostics& d = v.diag;
      fallback += d.mpc_fallback ? 1 : 0;
      // (16') and (23') hold for the applied first inputs (tolerance: feasibility promise
      // scaled by |a| |u|, e.g. ~30 m * 2 m/s at start-up).
      const double sp = 1.0 + std::fabs(static_cast<double>(d.v_p_rate_bound)) * 10;
      const double sv = 1.0 + std::fabs(static_cast<double>(d.v_v_rate_bound)) * 10;
      if (d.mpc_velocity.status != SolverStatus::kInfeasibleRelaxed) {
        REQUIRE(static_cast<double>(d.v_v_rate_cmd - d.v_v_rate_bound) <= feas_tol(sv));
      }
      REQUIRE(static_cast<double>(d.v_p_rate_cmd - d.v_p_rate_bound) <= feas_tol(sp));
      // Lyapunov decrease: the bound is -s e^T L1 Kp e <= 0, so V_p' <= 0 every step.
      REQUIRE(d.v_p_rate_bound <= R(0));
      REQUIRE(d.v_v_rate_bound <= R(0));
    }
  }
  REQUIRE(fallback == 0);
}

TEST_CASE("joint factorisation budget: the velocity layer gets what the position layer left") {
  // Start-up of the paper scenario (the steps that need the most factorisations), once with a
  // joint budget below the two caps' sum and once without one.
  sim::Scenario s = sim::load_scenario(test::scenario_path("paper_dlmpc.toml"));
  s.duration = 3.0;
  const int cap_p = s.controller.mpc.position.max_qp_iterations;
  const int cap_v = s.controller.mpc.velocity.max_qp_iterations;
  constexpr int kBudget = 20;
  REQUIRE(kBudget < cap_p + cap_v);
  s.controller.mpc.step_qp_iterations = kBudget;
  int limited = 0;
  for (const auto& row : sim::run_sil(s).steps) {
    for (const auto& v : row) {
      const int p = v.diag.mpc_position.qp_iterations;
      const int u = v.diag.mpc_velocity.qp_iterations;
      REQUIRE(p <= cap_p);
      REQUIRE(u >= 1);
      REQUIRE(u <= std::max(1, kBudget - p));
      if (p + u == kBudget || (p >= kBudget - 1 && u == 1)) ++limited;
    }
  }
  REQUIRE(limited > 0);  // the budget was the binding cap somewhere
  // Off: the layers' own caps only, and some start-up step needs more than the budget.
  s.controller.mpc.step_qp_iterations = 0;
  int above = 0;
  for (const auto& row : sim::run_sil(s).steps) {
    for (const auto& v : row) {
      const int p = v.diag.mpc_position.qp_iterations;
      const int u = v.diag.mpc_velocity.qp_iterations;
      REQUIRE(p <= cap_p);
      REQUIRE(u <= cap_v);
      if (p + u > kBudget) ++above;
    }
  }
  REQUIRE(above > 0);
}

TEST_CASE("mpc scenario table: optional, strict, and reaches the controller configuration") {
  const std::string base = test::scenario_path("paper_dlmpc.toml");
  std::ifstream in(base);
  std::stringstream text;
  text << in.rdbuf();
  auto load_with = [&](const std::string& table) {
    const std::string path = std::string("/tmp/auv_test_mpc_table.toml");
    std::ofstream(path) << text.str() << "\n" << table;
    return sim::load_scenario(path);
  };
  const sim::Scenario s = load_with(
      "[mpc]\nmax_sqp_iterations = 7\nmax_qp_iterations = 99\ninput_cost = \"literal\"\n"
      "state_penalty = 5.0\n");
  const ControllerConfig c = sim::controller_config(s, 1);
  REQUIRE(c.mpc.position.max_sqp_iterations == 7);
  REQUIRE(c.mpc.velocity.max_qp_iterations == 99);
  REQUIRE(c.mpc.literal_input_cost);
  REQUIRE(c.mpc.velocity.state_penalty == R(5));
  // Without the table: the firmware defaults.
  const ControllerConfig d = sim::controller_config(sim::load_scenario(base), 1);
  REQUIRE(d.mpc.position.max_sqp_iterations == SolverSettings{}.max_sqp_iterations);
  REQUIRE_FALSE(d.mpc.literal_input_cost);
  auto error_of = [&](const std::string& table) {
    try {
      load_with(table);
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  REQUIRE_THAT(error_of("[mpc]\nmax_sqp_iteration = 3\n"),
               Catch::Contains("mpc.max_sqp_iteration"));
  REQUIRE_THAT(error_of("[mpc]\ninput_cost = \"paper\"\n"), Catch::Contains("mpc.input_cost"));
  REQUIRE_THAT(error_of("[mpc]\nmax_qp_iterations = 0\n"),
               Catch::Contains("mpc.max_qp_iterations"));
  REQUIRE_THAT(error_of("[mpc]\nstate_penalty = -1.0\n"), Catch::Contains("mpc.state_penalty"));
}

TEST_CASE("hierarchical_dlmpc safeguards: optional, strict, and reach the configuration") {
  std::ifstream in(test::scenario_path("paper.toml"));
  std::stringstream text;
  text << in.rdbuf();
  // Keys go into the scenario's own [hierarchical_dlmpc] table (TOML forbids a second one), or
  // into a new one at the end when the scenario has none (the firmware's defaults).
  auto load_with = [&](const std::string& keys) {
    std::string t = text.str();
    const std::size_t table = t.find("[hierarchical_dlmpc]");
    if (table == std::string::npos) {
      t += "\n[hierarchical_dlmpc]\n" + keys;
    } else {
      t.insert(t.find('\n', table) + 1, keys);
    }
    const std::string path = std::string("/tmp/auv_test_hier_table.toml");
    std::ofstream(path) << t;
    return sim::load_scenario(path);
  };
  sim::Scenario sc = load_with(
      "model_uncertainty = 0.5\nvelocity_margin = 0.03\nlyapunov_share = 1.0\n"
      "pitch_budget_share = 0.2\nyaw_budget_share = 0.4\nattitude_floor = 0.1\n");
  sc.scheme = "hierarchical_dlmpc";
  const ControllerConfig c = sim::controller_config(sc, 0);
  REQUIRE(c.mpc.model_uncertainty == R(0.5));
  REQUIRE(c.mpc.velocity_margin == R(0.03));
  REQUIRE(c.mpc.lyapunov_share == R(1));
  REQUIRE(c.mpc.pitch_budget_share == R(0.2));
  REQUIRE(c.mpc.yaw_budget_share == R(0.4));
  REQUIRE(c.mpc.attitude_floor == R(0.1));
  const ControllerConfig d = sim::controller_config(load_with(""), 0);
  REQUIRE(d.mpc.model_uncertainty == MpcSettings{}.model_uncertainty);
  REQUIRE(d.mpc.velocity_margin == MpcSettings{}.velocity_margin);
  REQUIRE(d.mpc.lyapunov_share == MpcSettings{}.lyapunov_share);
  auto error_of = [&](const std::string& keys) {
    try {
      load_with(keys);
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  REQUIRE_THAT(error_of("lyapunov_share = 0.0\n"),
               Catch::Contains("hierarchical_dlmpc.lyapunov_share"));
  REQUIRE_THAT(error_of("velocity_margin = 0.9\n"),
               Catch::Contains("hierarchical_dlmpc.velocity_margin"));
  REQUIRE_THAT(error_of("model_uncertainty = -1.0\n"),
               Catch::Contains("hierarchical_dlmpc.model_uncertainty"));
  REQUIRE_THAT(error_of("model_uncertanty = 0.1\n"),
               Catch::Contains("hierarchical_dlmpc.model_uncertanty"));
  REQUIRE_THAT(error_of("yaw_budget_share = 1.5\n"),
               Catch::Contains("hierarchical_dlmpc.yaw_budget_share"));
  REQUIRE_THAT(error_of("attitude_floor = 0.0\n"),
               Catch::Contains("hierarchical_dlmpc.attitude_floor"));
  // The firmware refuses a configuration outside the same ranges.
  ControllerConfig bad = c;
  bad.mpc.lyapunov_share = R(0);
  REQUIRE(validate(bad) == Status::kInvalidArgument);
  bad = c;
  bad.mpc.pitch_budget_share = R(-0.1);
  REQUIRE(validate(bad) == Status::kInvalidArgument);
  bad = c;
  bad.mpc.attitude_floor = R(0);  // the budget divides by it
  REQUIRE(validate(bad) == Status::kInvalidArgument);
}

TEST_CASE("a numerical failure of a layer falls back to the bounded backstepping laws") {
  sim::Scenario s = sim::load_scenario(test::scenario_path("paper_dlmpc.toml"));
  ControllerConfig c = sim::controller_config(s, 0);
  // Without the coupling gate: the gate gives an absurdly far neighbour a zero weight.
  c.mpc.coupling_radius = R(0);
  FormationController fc;
  REQUIRE(fc.configure(c) == Status::kOk);
  NavSolution nav;
  nav.eta = s.vehicles[0].eta0.cast<real_t>();
  REQUIRE(fc.on_nav(nav) == Status::kOk);
  // A finite but absurd neighbour broadcast (max/4 m) passes on_trajectory's finiteness check
  // and overflows the formation cost: the position layer reports a numerical failure.
  TrajectoryBroadcast b;
  b.vehicle_index = c.neighbours.index[0];
  b.length = 11;
  b.period = c.control_period;
  b.stamp = 0;
  for (auto& e : b.eta) e = Vec5::Constant(std::numeric_limits<real_t>::max() / R(4));
  REQUIRE(fc.on_trajectory(b) == Status::kOk);
  ControlOutput out;
  {
    test::NoHeapScope guard;
    REQUIRE(fc.step(0, &out) == Status::kOk);
  }
  REQUIRE(out.diag.mpc_fallback);
  REQUIRE(out.diag.scheme == Scheme::kHierarchicalDlmpc);
  for (int i = 0; i < 5; ++i) {
    REQUIRE(std::isfinite(out.command.tau[i]));
    REQUIRE(std::fabs(out.command.tau[i]) <= c.limits.tau_max[i]);
  }
}
