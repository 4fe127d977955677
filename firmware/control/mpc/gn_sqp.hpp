// Gauss-Newton SQP for the fixed-size OCP of ocp_types.hpp, heap-free and bounded: the outer
// loop and its line search. The parts it is built from, one file each:
//   * state_box_lagrangian.hpp: the state box x_lo <= x_k <= x_hi as an augmented Lagrangian
//     (part of the merit and of the Gauss-Newton model; first-order multiplier updates after
//     every iteration, warm-started with the inputs, so the box is met as a hard constraint,
//     or as an exact L1 penalty once a multiplier reaches state_multiplier_max);
//   * halfspace_qp.hpp: the QP with the Lyapunov halfspace on u_0, lambda by an exact Newton
//     step inside a bisection bracket, on top of
//   * box_qp.hpp: projected Newton on the input box for fixed lambda, whose Newton directions
//     come from
//   * masked_riccati.hpp: one Riccati sweep per face, with factor reuse between faces;
//   * single_shooting.hpp: the rollout through the prediction model and the Gauss-Newton model
//     of the cost the QP minimises.
//
// Outer loop (capped by settings.max_sqp_iterations): single-shooting rollout of the current
// inputs through the prediction model, the QP above in the input steps du (capped by
// settings.max_qp_iterations Riccati factorisations in total), backtracking on the
// exact-penalty merit J + box terms + weight * max(0, a^T u_0 - b). Whatever happens, the
// returned u_0 is finally projected exactly onto box and halfspace
// (box_halfspace_projection.hpp).
//
// Problem concept (see position_layer.hpp, velocity_layer.hpp):
//   using Dims = OcpDims<NX, NU, N>;
//   bool step(int k, const X& x, const U& u, X* x_next, MXX* A, MXU* B) const;  // A, B nullable
//   real_t state_cost(int k, const X& x, X* grad, X* hess_diag) const;          // k = 1..N
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "firmware/control/mpc/box_halfspace_projection.hpp"
#include "firmware/control/mpc/box_qp.hpp"
#include "firmware/control/mpc/halfspace_qp.hpp"
#include "firmware/control/mpc/ocp_bounds.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/single_shooting.hpp"
#include "firmware/control/mpc/solver_settings.hpp"
#include "firmware/control/mpc/state_box_lagrangian.hpp"

namespace auv {

template <class Problem>
class GaussNewtonSqp {
 public:
  using D = typename Problem::Dims;
  AUV_OCP_DIM_NAMES(D);
  using StateBox = StateBoxLagrangian<D>;
  using Shooting = SingleShooting<Problem>;

  // Solves from the warm start in sol->u (clipped into the box first; if !sol->valid the
  // input references u_ref are used). On kNumericalFailure sol->valid is false and sol->u must
  // not be applied.
  static SolverStats solve(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                           OcpWorkspace<D>* w, OcpSolution<D>* sol) {
    SolverStats st;
    st.status = SolverStatus::kNumericalFailure;
    if (!ocp_data_valid(d) || !StateBox::settings_valid(s)) {
      sol->valid = false;
      return st;
    }
    warm_start(d, s, sol);
    w->xbar = &sol->x;
    w->y = &sol->y;
    w->rho = R(2) * s.state_penalty;
    Progress pr;
    if (!Shooting::rollout(problem, d, s, sol->y, sol->u, &sol->x, &w->A, &w->B, &pr.cost,
                           &pr.merit)) {
      sol->valid = false;
      return st;
    }
    Shooting::linearise_cost(problem, d, sol->u, sol->x, w);
    pr.lambda = sol->valid ? sol->lambda : R(0);
    if (!(pr.lambda >= R(0)) || !std::isfinite(pr.lambda)) pr.lambda = 0;
    pr.qp_left = s.max_qp_iterations;
    pr.damping_start = R(2) * d.r.maxCoeff();
    w->damping = 0;
    // Step tolerance relative to the input box (forces ~500 N, velocities ~2 m/s).
    pr.step_tol = s.step_tol * std::fmax(R(1), d.u_hi.cwiseAbs().maxCoeff());
    for (int it = 0; it < s.max_sqp_iterations; ++it) {
      st.sqp_iterations = static_cast<std::uint16_t>(it + 1);
      const Outcome o = iterate(problem, d, s, w, sol, &pr);
      if (o == Outcome::kStop) break;
      if (o == Outcome::kConverged) {
        pr.converged = true;
        break;
      }
    }
    finish(problem, d, s, w, sol, &pr, &st);
    return st;
  }

  // NLP cost of an input trajectory and its predicted states (used by tests and the IPOPT
  // cross-check; the state box is a constraint there, not part of the cost).
  static bool evaluate(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                       const UTraj& u, XTraj* x, real_t* cost) {
    StateMultipliers<D> zero;
    for (int k = 0; k < N; ++k) {
      zero.hi[k].setZero();
      zero.lo[k].setZero();
    }
    real_t merit = 0;
    return Shooting::rollout(problem, d, s, zero, u, x, nullptr, nullptr, cost, &merit);
  }

  // Largest state-box violation of x_1..x_N (0 when all are inside).
  static real_t state_violation(const OcpData<D>& d, const XTraj& x) {
    return StateBox::violation(d, x);
  }

  // Shifts a solution by one sample (u_k <- u_{k+1}, last held; the state-box multipliers
  // likewise): the receding-horizon warm start.
  static void shift(OcpSolution<D>* sol) {
    for (int k = 0; k + 1 < N; ++k) {
      sol->u[k] = sol->u[k + 1];
      sol->y.hi[k] = sol->y.hi[k + 1];
      sol->y.lo[k] = sol->y.lo[k + 1];
    }
  }

 private:
  using Qp = HalfspaceQp<D>;
  enum class Outcome { kContinue, kStop, kConverged };

  // The outer loop's state between iterations.
  struct Progress {
    real_t cost = 0;   // NLP cost of the iterate
    real_t merit = 0;  // cost + state-box terms at the current multipliers
    real_t lambda = 0;
    // Weight of the halfspace violation in the line search's merit: kept above lambda, so
    // that the QP step is a descent direction of the exact penalty.
    real_t halfspace_weight = 0;
    int qp_left = 0;  // Riccati factorisations left
    // Levenberg-Marquardt damping (w->damping) after the first cut step: Gauss-Newton steps
    // are too long where the residuals are large (start-up, tens of metres); the damping grows
    // when the line search has to cut the step and shrinks when the full step is accepted. It
    // does not change the fixed point (du = 0).
    real_t damping_start = 0;
    real_t step_tol = 0;
    real_t last_step = 0;
    real_t stat = -1;  // projected stationarity of the current iterate, < 0 until computed
    bool relaxed = false;
    bool last_qp_exact = false;
    bool converged = false;
    // The last line search of this solve cut its full step: the next full step is likely cut
    // too (the start-up transient), so it is rolled out without its Jacobians.
    bool full_step_cut = false;
  };

  // Warm start clipped into the input box (u_ref where it is unusable); multipliers likewise.
  static void warm_start(const OcpData<D>& d, const SolverSettings& s, OcpSolution<D>* sol) {
    for (int k = 0; k < N; ++k) {
      const U guess = sol->valid ? sol->u[k] : d.u_ref[k];
      sol->u[k] = clip_box<NU>(all_finite_vec<NU>(guess) ? guess : U(d.u_ref[k]), input_lo(d, k),
                               input_hi(d, k));
    }
    StateBox::clamp_warm_start(s, sol->valid, &sol->y);
  }

  // One Gauss-Newton iteration: QP, then either a multiplier update (the QP step is zero) or
  // the line search and the move to the accepted point.
  static Outcome iterate(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                         OcpWorkspace<D>* w, OcpSolution<D>* sol, Progress* pr) {
    pr->stat = -1;  // the QP changes lambda
    for (int k = 0; k < N; ++k) {
      w->dlo[k] = input_lo(d, k) - sol->u[k];
      w->dhi[k] = input_hi(d, k) - sol->u[k];
      w->du[k].setZero();
    }
    bool qp_relaxed = false;
    bool exact = false;
    if (!Qp::solve(d, s, sol->u[0], &pr->lambda, &pr->qp_left, w, &exact, &qp_relaxed)) {
      return Outcome::kStop;
    }
    pr->last_qp_exact = exact;
    pr->relaxed = qp_relaxed;
    real_t step = 0;
    for (int k = 0; k < N; ++k) step = std::fmax(step, w->du[k].cwiseAbs().maxCoeff());
    // A short step is not enough where the cost is flat (a step of 1e-5 of the box with
    // curvature 0.05 leaves a gradient 1e2 above kkt_tol): it also has to be stationary.
    if (exact && step <= pr->step_tol && stationary(d, s, *sol, w, pr)) {
      pr->last_step = step;
      // Stationary for these multipliers: converged if they are consistent with the states
      // (primal-dual residual), else a first-order multiplier update and another iteration.
      if (StateBox::update_multipliers(d, s, sol->x, &sol->y) <= s.state_tol) {
        return Outcome::kConverged;
      }
      pr->stat = -1;
      pr->merit = pr->cost + StateBox::value(d, s, sol->y, sol->x);
      Shooting::linearise_cost(problem, d, sol->u, sol->x, w);
      return Outcome::kContinue;
    }
    real_t cost_trial = 0, merit_trial = 0;
    const real_t alpha = line_search(problem, d, s, *sol, w, pr, &cost_trial, &merit_trial);
    const bool trial_jacobians = alpha == R(1) && !pr->full_step_cut;
    const bool jacobians_overwritten = !pr->full_step_cut;
    pr->full_step_cut = !(alpha == R(1));
    // No decrease along a descent direction: rounding floor reached. The full-step trial wrote
    // its Jacobians over the iterate's; finish() needs the iterate's again (its gradient).
    if (!(alpha > R(0))) {
      if (jacobians_overwritten) {
        real_t cost = 0, merit = 0;
        Shooting::rollout(problem, d, s, sol->y, sol->u, &sol->x, &w->A, &w->B, &cost, &merit);
      }
      return Outcome::kStop;
    }
    sol->u = w->u_trial;
    pr->stat = -1;
    if (trial_jacobians) {
      sol->x = w->x_trial;
    } else if (!Shooting::rollout(problem, d, s, sol->y, sol->u, &sol->x, &w->A, &w->B, &cost_trial,
                                  &merit_trial)) {
      return Outcome::kStop;
    }
    pr->last_step = alpha * step;
    // First-order multiplier update at the new iterate (the merit of the next iteration is
    // the augmented Lagrangian with the new multipliers).
    const real_t resid = StateBox::update_multipliers(d, s, sol->x, &sol->y);
    pr->cost = cost_trial;
    pr->merit = resid > R(0) ? pr->cost + StateBox::value(d, s, sol->y, sol->x) : merit_trial;
    Shooting::linearise_cost(problem, d, sol->u, sol->x, w);
    if (alpha < R(1)) {
      w->damping = w->damping > R(0) ? R(4) * w->damping : pr->damping_start;
    } else {
      w->damping = w->damping > R(1e-6) * pr->damping_start ? R(0.25) * w->damping : R(0);
    }
    if (exact && alpha == R(1) && pr->last_step <= pr->step_tol && resid <= s.state_tol &&
        stationary(d, s, *sol, w, pr)) {
      return Outcome::kConverged;
    }
    return Outcome::kContinue;
  }

  // Projected Lagrangian gradient of the current iterate within kkt_tol (1 + |merit|) /
  // min|u_hi|; the value is kept in pr->stat for finish().
  static bool stationary(const OcpData<D>& d, const SolverSettings& s, const OcpSolution<D>& sol,
                         OcpWorkspace<D>* w, Progress* pr) {
    pr->stat = projected_stationarity(d, sol, pr->lambda, pr->relaxed, w);
    return pr->stat <= s.kkt_tol * gradient_scale(d, *pr);
  }

  static real_t gradient_scale(const OcpData<D>& d, const Progress& pr) {
    return (R(1) + std::fabs(pr.merit)) / d.u_hi.cwiseAbs().minCoeff();
  }

  // Backtracking (Armijo) on the exact-penalty merit along u + alpha du; the accepted trial in
  // w->u_trial, w->x_trial (and, for alpha = 1 unless pr->full_step_cut, its Jacobians in
  // w->A, w->B, which then no longer hold the iterate's).
  // Returns alpha, 0 if none.
  static real_t line_search(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                            const OcpSolution<D>& sol, OcpWorkspace<D>* w, Progress* pr,
                            real_t* cost_trial, real_t* merit_trial) {
    if (R(2) * pr->lambda > pr->halfspace_weight) pr->halfspace_weight = R(2) * pr->lambda;
    const real_t weight = pr->halfspace_weight;
    const real_t b_eff = effective_b(d);
    const real_t viol0 = std::fmax(R(0), d.a.dot(sol.u[0]) - b_eff);
    // A stationarity test of this iterate (pr->stat >= 0) has already left its gradient in w.
    if (pr->stat < R(0)) cost_gradient(d, w);
    real_t dir = 0;
    for (int k = 0; k < N; ++k) dir += w->grad[k].dot(w->du[k]);
    dir -= weight * viol0;
    const real_t phi0 = pr->merit + weight * viol0;
    real_t alpha = 1;
    for (int ls = 0; ls <= s.max_line_search; ++ls) {
      for (int k = 0; k < N; ++k) w->u_trial[k] = sol.u[k] + alpha * w->du[k];
      // The full step is rolled out with its Jacobians unless the last one was cut
      // (pr->full_step_cut); shorter trials without, and the caller linearises the accepted
      // one if it has none.
      const bool jac = ls == 0 && !pr->full_step_cut;
      // The gradient of the iterate is in dir already, so the full step's Jacobians go straight
      // into w->A, w->B (no second set in the workspace, no copy when it is accepted).
      if (Shooting::rollout(problem, d, s, sol.y, w->u_trial, &w->x_trial, jac ? &w->A : nullptr,
                            jac ? &w->B : nullptr, cost_trial, merit_trial)) {
        const real_t viol = std::fmax(R(0), d.a.dot(w->u_trial[0]) - b_eff);
        const real_t phi = *merit_trial + weight * viol;
        if (phi <= phi0 + R(1e-4) * alpha * std::fmin(dir, R(0))) return alpha;
      }
      alpha *= R(0.5);
    }
    return 0;
  }

  // KKT test of the last iterate, the safeguard projection of u_0, and the statistics.
  static void finish(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                     OcpWorkspace<D>* w, OcpSolution<D>* sol, Progress* pr, SolverStats* st) {
    const real_t stat =
        pr->stat >= R(0) ? pr->stat : projected_stationarity(d, *sol, pr->lambda, pr->relaxed, w);
    st->kkt_stationarity = stat;
    const real_t resid = StateBox::residual(d, s, sol->x, sol->y);
    // Near the optimum the merit's decrease can fall below rounding before the step does
    // (the line search then stops the loop). If the last QP was solved exactly, the projected
    // Lagrangian gradient is at its tolerance and the multipliers are consistent, that iterate
    // is a KKT point.
    if (!pr->converged && pr->last_qp_exact && stat <= s.kkt_tol * gradient_scale(d, *pr) &&
        resid <= s.state_tol) {
      pr->converged = true;
    }
    // Safeguard: the first input satisfies box and halfspace exactly, whenever we stopped.
    const BoxHalfspaceProjection<NU> proj =
        project_box_halfspace<NU>(sol->u[0], d.u0_lo, d.u0_hi, d.a, d.b);
    if (!proj.feasible) pr->relaxed = true;
    if ((proj.u - sol->u[0]).cwiseAbs().maxCoeff() > R(0)) {
      sol->u[0] = proj.u;
      if (!Shooting::rollout(problem, d, s, sol->y, sol->u, &sol->x, nullptr, nullptr, &pr->cost,
                             &pr->merit)) {
        sol->valid = false;
        return;
      }
    }
    const real_t lambda = pr->lambda;
    st->kkt_complementarity = std::fabs(lambda * (d.a.dot(sol->u[0]) - d.b));
    st->halfspace_violation = std::fmax(R(0), d.a.dot(sol->u[0]) - d.b);
    st->state_violation = StateBox::violation(d, sol->x);
    st->state_residual = resid;
    st->cost = pr->cost;
    st->lambda = lambda;
    st->last_step = pr->last_step;
    st->qp_iterations = static_cast<std::uint16_t>(s.max_qp_iterations - pr->qp_left);
    if (pr->relaxed) {
      st->status = SolverStatus::kInfeasibleRelaxed;
    } else if (!pr->converged) {
      st->status = SolverStatus::kIterationCap;
    } else {
      st->status = StateBox::capped(d, s, sol->x, sol->y) ? SolverStatus::kStateBoxRelaxed
                                                          : SolverStatus::kConverged;
    }
    sol->lambda = lambda;
    sol->valid = true;
  }

  // Inf-norm of the projected Lagrangian gradient at the iterate (before the safeguard
  // projection): components pushing against an active input bound, and with the relaxation
  // the components of u_0 it fixed, do not count.
  static real_t projected_stationarity(const OcpData<D>& d, const OcpSolution<D>& sol,
                                       real_t lambda, bool relaxed, OcpWorkspace<D>* w) {
    cost_gradient(d, w);
    real_t stat = 0;
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < NU; ++i) {
        real_t g = w->grad[k][i] + (k == 0 ? lambda * d.a[i] : R(0));
        if (sol.u[k][i] <= input_lo(d, k)[i]) g = std::fmin(g, R(0));
        if (sol.u[k][i] >= input_hi(d, k)[i]) g = std::fmax(g, R(0));
        if (k == 0 && relaxed && d.a[i] != R(0)) g = 0;
        stat = std::fmax(stat, std::fabs(g));
      }
    }
    return stat;
  }

  // Gradient of the NLP cost at the current iterate (the QP gradient at du = 0, lambda = 0).
  static void cost_gradient(const OcpData<D>& d, OcpWorkspace<D>* w) {
    for (int k = 0; k < N; ++k) w->du_trial[k].setZero();
    ProjectedNewtonBoxQp<D>::gradient(d, *w, R(0), w->du_trial, &w->grad, &w->dx);
  }

  // b, or the best the box can do when box and halfspace do not intersect.
  static real_t effective_b(const OcpData<D>& d) {
    return std::fmax(d.b, box_min_dot<NU>(d.a, d.u0_lo, d.u0_hi));
  }
};

}  // namespace auv
