// Scheme (b): the conventional single-layer DLMPC of Wei, Shen & Shi [30], extended from 3-DOF
// to our 5-DOF model (docs/baselines.md). One OCP on the full dynamics (FullDynamicsProblem:
// state [eta; nu], input tau), formation and tracking terms with the neighbours' broadcasts,
// input box, state box (augmented Lagrangian, as scheme (a)), and the contraction constraint of
// [30] on the first input:
//
//   V_b = 1/2 e^T Kp e + 1/2 s^T M_eta s,  s = eta' - eta'_rr,  eta'_rr = eta_ir' - Lambda e
//   tau_bs = M* nu_r' + C*(nu) nu_r + D*(nu) nu_r - J^T (Kp e + Kd s) - tau_d_hat,
//            nu_r = J^-1 eta'_rr                       (Fossen's body-frame backstepping law)
//   V_b'(tau_0) <= V_b'(tau_bs)   <=>   (J^-1 s)^T tau_0 <= (J^-1 s)^T tau_bs
//
// (tau enters V_b' only through s^T M_eta J M*^-1 tau = (J^-1 s)^T tau.) As for scheme (a), the
// comparison law must lie in the force box for the constraint to be feasible during the
// transient; here it is clipped into the box (docs/baselines.md says what that costs).
// Same solver as scheme (a): GaussNewtonSqp instantiated with 10 states.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/controller_config.hpp"
#include "firmware/control/mpc/full_dynamics_problem.hpp"
#include "firmware/control/mpc/gn_sqp.hpp"
#include "firmware/control/mpc/mpc_input.hpp"
#include "firmware/core/status.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

template <int N>
class ConventionalDlmpc {
 public:
  using Problem = FullDynamicsProblem<N>;
  using Solver = GaussNewtonSqp<Problem>;
  using Dims = typename Problem::Dims;

  using Input = MpcInput;

  struct Output {
    Vec5 tau = Vec5::Zero();
    std::array<Vec5, N + 1> eta_plan{};
    SolverStats stats{};
    Vec5 eta_error = Vec5::Zero();
    real_t v_b = 0;                   // V_b at the current state
    real_t rate_cmd = 0;              // (J^-1 s)^T tau_0: the tau-dependent part of V_b'
    real_t rate_bound = 0;            // (J^-1 s)^T tau_bs (clipped law)
    bool comparison_clipped = false;  // tau_bs had to be clipped into the force box
  };

  void reset() {
    sol_.valid = false;
    sol_.lambda = 0;
  }

  // kNonFinite: the solver failed numerically (the caller falls back to the bounded laws).
  Status step(const ControllerConfig& c, const Model& model, const Input& in, Output* out);

  const Problem& problem() const { return problem_; }
  const OcpData<Dims>& data() const { return data_; }
  const OcpSolution<Dims>& solution() const { return sol_; }

 private:
  Problem problem_{};
  OcpData<Dims> data_{};
  OcpWorkspace<Dims> ws_{};
  OcpSolution<Dims> sol_{};
};

}  // namespace auv
