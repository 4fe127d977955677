// Settings, status and statistics of the Gauss-Newton SQP solver (gn_sqp.hpp). Plain data:
// the settings are copied in from the controller configuration, the statistics go out in the
// step diagnostics.
#pragma once

#include <cstdint>

#include "firmware/core/config.hpp"

namespace auv {

enum class SolverStatus : std::uint8_t {
  kConverged = 0,          // KKT point of the NLP to the tolerances below
  kIterationCap = 1,       // stopped at an outer or inner cap; u0 still feasible
  kInfeasibleRelaxed = 2,  // box and Lyapunov halfspace do not meet: u0 is the box point
                           // closest to satisfying the halfspace (min a^T u over the box)
  kNumericalFailure = 3,   // non-finite data or a non-positive pivot: no output
  kStateBoxRelaxed = 4,    // converged, but a state box cannot be met: its multiplier reached
                           // state_multiplier_max, the trajectory minimises the exact penalty
};

constexpr const char* to_string(SolverStatus s) {
  switch (s) {
    case SolverStatus::kConverged:
      return "converged";
    case SolverStatus::kIterationCap:
      return "iteration cap";
    case SolverStatus::kInfeasibleRelaxed:
      return "infeasible (relaxed)";
    case SolverStatus::kNumericalFailure:
      return "numerical failure";
    case SolverStatus::kStateBoxRelaxed:
      return "state box relaxed";
  }
  return "unknown";
}

struct SolverSettings {
  std::uint16_t max_sqp_iterations = 2;  // outer cap: Gauss-Newton linearisations per solve
  std::uint16_t max_qp_iterations = 24;  // inner cap: Riccati factorisations per QP
  std::uint8_t max_line_search = 10;     // backtracking halvings (SQP merit and QP arc)
  // Converged when the SQP step is below step_tol (inf-norm, relative to the input box) after
  // an exactly solved QP and the projected Lagrangian gradient is within kkt_tol (below): a
  // short step alone is not stationary where the cost is flat. Float builds cannot resolve
  // 1e-9; the defaults follow the scalar.
  real_t step_tol = sizeof(real_t) == 8 ? R(1e-9) : R(1e-5);
  // Also converged when the line search stops at the rounding floor after an exactly solved QP
  // with the projected Lagrangian gradient <= kkt_tol (1 + |J|) / min|u_hi| (the same scale
  // the KKT test uses).
  real_t kkt_tol = sizeof(real_t) == 8 ? R(1e-7) : R(1e-3);
  // Halfspace satisfied inside the QP to halfspace_tol * (1 + |b|).
  real_t halfspace_tol = sizeof(real_t) == 8 ? R(1e-12) : R(1e-6);
  // State boxes by an augmented Lagrangian (docs/solver.md): penalty weight rho / 2 of the
  // quadratic term, multiplier cap (above it the box term is an exact L1 penalty of this weight
  // plus the quadratic), and the primal-dual residual |P(y + rho g) - y| / rho for convergence,
  // relative to 1 + |bound|.
  real_t state_penalty = R(1e4);
  real_t state_multiplier_max = R(1e7);
  real_t state_tol = sizeof(real_t) == 8 ? R(1e-9) : R(1e-5);
};

struct SolverStats {
  SolverStatus status = SolverStatus::kNumericalFailure;
  std::uint16_t sqp_iterations = 0;
  std::uint16_t qp_iterations = 0;  // Riccati factorisations in total
  real_t cost = 0;                  // NLP cost at the returned trajectory
  real_t kkt_stationarity = 0;      // inf-norm of the projected Lagrangian gradient
  real_t kkt_complementarity = 0;   // |lambda (a^T u0 - b)|
  real_t halfspace_violation = 0;   // max(0, a^T u0 - b) of the returned u0 (0 unless relaxed)
  real_t state_violation = 0;       // largest predicted state-box violation of x_1..x_N
  real_t state_residual = 0;        // state-box primal-dual residual (see state_tol)
  real_t lambda = 0;                // multiplier of the Lyapunov halfspace
  real_t last_step = 0;             // inf-norm of the last SQP step
};

}  // namespace auv
