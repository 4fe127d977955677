// Scheme (a): the two DLMPC layers of Algorithm 1 for one vehicle, with their Lyapunov
// constraints built from the bounded virtual laws (backstepping.hpp):
//   position layer (16'): V_p'(nu_0) <= -s_p e^T L1 Kp e          (s_p: bounded law (14))
//   velocity layer (23'): V_v'(tau_0) <= -s_v ve^T L2 Kv ve       (s_v: bounded law (21))
// The bounded law itself satisfies each with equality whenever its feed-forward fits the box,
// so both are always feasible then (the paper's (16)/(23) are not during the transient; see
// docs/solver.md). All memory is in this object (fixed size, horizon N a template parameter).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/controller_config.hpp"
#include "firmware/control/mpc/gn_sqp.hpp"
#include "firmware/control/mpc/mpc_input.hpp"
#include "firmware/control/mpc/position_layer.hpp"
#include "firmware/control/mpc/velocity_layer.hpp"
#include "firmware/core/status.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

template <int N>
class HierarchicalDlmpc {
 public:
  using PositionProblem = PositionLayerProblem<N>;
  using VelocityProblem = VelocityLayerProblem<N>;
  using PositionSolver = GaussNewtonSqp<PositionProblem>;
  using VelocitySolver = GaussNewtonSqp<VelocityProblem>;
  using Dims = typename PositionProblem::Dims;

  // What one step needs (all from the controller's messages and configuration).
  using Input = MpcInput;

  struct Output {
    Vec5 tau = Vec5::Zero();   // first force, inside the force box
    Vec5 nu_d = Vec5::Zero();  // first velocity of the position plan
    std::array<Vec5, N + 1> eta_plan{};
    SolverStats position{};
    SolverStats velocity{};
    Vec5 eta_error = Vec5::Zero();
    real_t v_p = 0, v_v = 0;
    real_t v_p_rate_cmd = 0, v_p_rate_bound = 0;
    real_t v_v_rate_cmd = 0, v_v_rate_bound = 0;
    real_t nu_scale = 1, tau_scale = 1;
  };

  void reset() {
    pos_sol_.valid = false;
    vel_sol_.valid = false;
    pos_sol_.lambda = 0;
    vel_sol_.lambda = 0;
    have_vel_prediction_ = false;
    vel_error_bound_.setZero();
  }

  // One step of Algorithm 1. kNonFinite / kSingular: a layer failed numerically (the caller
  // falls back to the bounded backstepping laws); the output is then not to be applied.
  Status step(const ControllerConfig& c, const Model& model, const Input& in, Output* out);

  // Problem data of the last step, for tests, benchmarks and the IPOPT cross-check.
  const PositionProblem& position_problem() const { return pos_problem_; }
  const OcpData<Dims>& position_data() const { return pos_data_; }
  const VelocityProblem& velocity_problem() const { return vel_problem_; }
  const OcpData<Dims>& velocity_data() const { return vel_data_; }
  const OcpSolution<Dims>& position_solution() const { return pos_sol_; }
  const OcpSolution<Dims>& velocity_solution() const { return vel_sol_; }
  // Warm starts as they were before the last step's solves (for replaying instances).
  const OcpSolution<Dims>& position_warm_start() const { return pos_warm_; }
  const OcpSolution<Dims>& velocity_warm_start() const { return vel_warm_; }

 private:
  // One solver workspace for both layers: the layers solve one after the other and a solve
  // depends on nothing a previous solve left in it (its arrays are written before they are
  // read, the kept factors are invalidated by each new linearisation, and the state-face flags
  // it finds are only compared with before its first factorisation, which is a full one), so
  // the results are those of two workspaces, in half the memory.
  OcpWorkspace<Dims> ws_{};
  PositionProblem pos_problem_{};
  OcpData<Dims> pos_data_{};
  OcpSolution<Dims> pos_sol_{};
  OcpSolution<Dims> pos_warm_{};
  VelocityProblem vel_problem_{};
  OcpData<Dims> vel_data_{};
  OcpSolution<Dims> vel_sol_{};
  OcpSolution<Dims> vel_warm_{};
  // The velocity layer's last one-step prediction nu_1 (valid when its tau_0 was applied): the
  // next step's measured nu minus it is the model's one-step error, used in the first-input box.
  Vec5 vel_prediction_ = Vec5::Zero();
  Vec5 vel_error_bound_ = Vec5::Zero();  // decaying max of |one-step error| per axis
  bool have_vel_prediction_ = false;
};

}  // namespace auv
