// The masked Riccati recursion (masked_riccati.hpp) on its own: the face solution it returns is
// the minimiser of the QP on that face, and factor reuse between faces is bit for bit the
// full sweep.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "firmware/control/mpc/box_qp.hpp"
#include "firmware/control/mpc/gn_sqp.hpp"
#include "firmware/control/mpc/masked_riccati.hpp"
#include "tests/support/dlmpc_instances.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;
using Riccati = MaskedRiccati<Dims>;

namespace {

constexpr bool kDouble = sizeof(real_t) == 8;

const std::vector<DlmpcInstance>& instances() {
  static const std::vector<DlmpcInstance> v =
      test::record_instances("paper_dlmpc.toml", 60.0, 5, 20.0, 40);
  return v;
}

// Holds one random input of a random stage (or frees it), as the box QP does.
void toggle_random_input(sim::Rng* rng, OcpWorkspace<Dims>* w) {
  const auto j = static_cast<std::size_t>(rng->uniform(0, 9.99));
  const auto i = static_cast<std::size_t>(rng->uniform(0, 4.99));
  w->fixed[j][i] = !w->fixed[j][i];
  w->fix_value[j][i] = rng->uniform(0, 1) < 0.5 ? w->dlo[j][i] : w->dhi[j][i];
}

// After a face change at stage j the sweep redoes stages j..0 only; the result must be the
// full sweep's, bit for bit.
template <class Problem>
void check_factor_reuse(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
                        const OcpSolution<Dims>& warm, sim::Rng* rng) {
  OcpWorkspace<Dims> w;
  OcpSolution<Dims> sol = warm;
  GaussNewtonSqp<Problem>::solve(p, d, s, &w, &sol);  // leaves a realistic linearisation in w
  const real_t lambda = R(0.5) * (R(1) + sol.lambda);
  auto same = [](const OcpWorkspace<Dims>& a, const OcpWorkspace<Dims>& b) {
    for (int k = 0; k < 10; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      if (a.K[kk] != b.K[kk] || a.kff[kk] != b.kff[kk] || a.du_newton[kk] != b.du_newton[kk]) {
        return false;
      }
    }
    return a.w_lambda[0] == b.w_lambda[0];
  };
  for (int trial = 0; trial < 6; ++trial) {
    w.fact_valid = false;
    REQUIRE(Riccati::factor(d, lambda, &w));
    toggle_random_input(rng, &w);
    const real_t lambda2 = lambda * R(1.5);  // and move lambda, as the halfspace QP does
    REQUIRE(w.fact_valid);
    REQUIRE(Riccati::factor(d, lambda2, &w));
    const OcpWorkspace<Dims> reused = w;
    w.fact_valid = false;
    REQUIRE(Riccati::factor(d, lambda2, &w));
    REQUIRE(same(reused, w));
  }
}

// With the state box removed the QP is one quadratic: on a face, its minimiser has the held
// inputs at their values and a zero gradient in the free ones (checked with the box QP's own
// adjoint gradient, an independent computation). The tolerance is rounding relative to the
// gradient's scale at du = 0.
template <class Problem>
void check_face_minimiser(const Problem& p, OcpData<Dims> d, const SolverSettings& s,
                          const OcpSolution<Dims>& warm, sim::Rng* rng, double* worst) {
  const real_t inf = std::numeric_limits<real_t>::infinity();
  d.x_lo = d.x1_lo = Vec5::Constant(-inf);
  d.x_hi = d.x1_hi = Vec5::Constant(inf);
  OcpWorkspace<Dims> w;
  OcpSolution<Dims> sol = warm;
  GaussNewtonSqp<Problem>::solve(p, d, s, &w, &sol);
  typename Dims::UTraj zero{}, g0, g;
  for (auto& u : zero) u.setZero();
  typename Dims::XTraj dx;
  const real_t lambda = R(0.5) * (R(1) + sol.lambda);
  ProjectedNewtonBoxQp<Dims>::gradient(d, w, lambda, zero, &g0, &dx);
  double scale = 1;
  for (const auto& gk : g0) scale = std::fmax(scale, static_cast<double>(gk.cwiseAbs().maxCoeff()));
  for (int trial = 0; trial < 4; ++trial) {
    for (int m = 0; m < 3; ++m) toggle_random_input(rng, &w);
    w.fact_valid = false;
    {
      test::NoHeapScope guard;
      REQUIRE(Riccati::factor(d, lambda, &w));
    }
    ProjectedNewtonBoxQp<Dims>::gradient(d, w, lambda, w.du_newton, &g, &dx);
    for (std::size_t k = 0; k < 10; ++k) {
      for (int i = 0; i < 5; ++i) {
        if (w.fixed[k][i]) {
          REQUIRE(w.du_newton[k][i] == w.fix_value[k][i]);
        } else {
          *worst = std::fmax(*worst, std::fabs(static_cast<double>(g[k][i])) / scale);
        }
      }
    }
  }
}

}  // namespace

TEST_CASE("Riccati factor reuse equals the full sweep bit for bit") {
  sim::Rng rng(45);
  int n = 0;
  for (const DlmpcInstance& in : instances()) {
    if (++n % 16 != 0) continue;
    check_factor_reuse(in.position_problem, in.position_data, in.position_settings,
                       in.position_warm, &rng);
    check_factor_reuse(in.velocity_problem, in.velocity_data, in.velocity_settings,
                       in.velocity_warm, &rng);
  }
}

TEST_CASE("the masked Riccati sweep gives the minimiser of the QP on its face") {
  sim::Rng rng(46);
  int n = 0;
  double worst = 0;
  for (const DlmpcInstance& in : instances()) {
    if (++n % 16 != 0) continue;
    check_face_minimiser(in.position_problem, in.position_data, in.position_settings,
                         in.position_warm, &rng, &worst);
    check_face_minimiser(in.velocity_problem, in.velocity_data, in.velocity_settings,
                         in.velocity_warm, &rng, &worst);
  }
  INFO("largest free gradient / scale " << worst);
  REQUIRE(worst <= (kDouble ? 1e-9 : 1e-3));
}
