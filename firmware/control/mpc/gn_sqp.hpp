// Gauss-Newton SQP for the fixed-size OCP of ocp_types.hpp, heap-free and bounded.
//
// Outer loop (capped by settings.max_sqp_iterations): single-shooting rollout of the current
// inputs through the prediction model, Gauss-Newton QP in the input steps du with the exact
// linear constraints (input box, Lyapunov halfspace on u_0), backtracking on the exact-penalty
// merit J + box terms + rho max(0, a^T u_0 - b). The state box x_lo <= x_k <= x_hi is handled
// by an augmented Lagrangian: its PHR term (box_stage) is part of the merit and of the
// Gauss-Newton model, and its multipliers get a first-order update after every SQP iteration
// and are warm-started with the inputs, so over iterations (and control steps) the box is met
// as a hard constraint; a multiplier capped at state_multiplier_max turns that component into
// an exact L1 penalty, which is what an unreachable box (e.g. x_0 outside it) gets.
//
// QP (capped by settings.max_qp_iterations Riccati factorisations in total):
//   * for a fixed halfspace multiplier lambda, the box-constrained QP is solved by projected
//     Newton (Bertsekas 1982): the Newton direction on the current face (active inputs held) is
//     one Riccati recursion over the stages, masked in the active components; a projected arc
//     search handles face changes; it stops exactly when a full Newton step keeps the face.
//   * on a fixed face the solution is affine in lambda, and the same factorisation gives its
//     slope; lambda is updated by that exact Newton step inside a bisection bracket. So the
//     halfspace is an exact constraint of the QP, not a penalty.
// Whatever happens, the returned u_0 is finally projected exactly onto box and halfspace
// (box_halfspace_projection.hpp).
//
// Problem concept P (see position_layer.hpp, velocity_layer.hpp):
//   using Dims = OcpDims<NX, NU, N>;
//   bool step(int k, const X& x, const U& u, X* x_next, MXX* A, MXU* B) const;  // A, B nullable
//   real_t state_cost(int k, const X& x, X* grad, X* hess_diag) const;          // k = 1..N
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "firmware/control/mpc/box_halfspace_projection.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/small_cholesky.hpp"
#include "firmware/control/mpc/solver_settings.hpp"

namespace auv {

template <class Problem>
class GaussNewtonSqp {
  using P = Problem;

 public:
  using D = typename P::Dims;
  static constexpr int NX = D::NX;
  static constexpr int NU = D::NU;
  static constexpr int N = D::N;
  // Riccati value update on stages with held inputs: the general form in float, the collapsed
  // one in double (see riccati).
  static constexpr bool kJosephOnHeldStages = sizeof(real_t) < sizeof(double);
  using X = typename D::X;
  using U = typename D::U;
  using MXX = typename D::MXX;
  using MXU = typename D::MXU;
  using MUX = typename D::MUX;
  using MUU = typename D::MUU;
  using UTraj = typename D::UTraj;
  using XTraj = typename D::XTraj;

  // Solves from the warm start in sol->u (clipped into the box first; if !sol->valid the
  // input references u_ref are used). On kNumericalFailure sol->valid is false and sol->u must
  // not be applied.
  static SolverStats solve(const P& p, const OcpData<D>& d, const SolverSettings& s,
                           OcpWorkspace<D>* w, OcpSolution<D>* sol) {
    SolverStats st;
    st.status = SolverStatus::kNumericalFailure;
    if (!data_finite(d) || !settings_valid(s)) {
      sol->valid = false;
      return st;
    }
    for (int k = 0; k < N; ++k) {
      const U guess = sol->valid ? sol->u[k] : d.u_ref[k];
      sol->u[k] =
          clip_box<NU>(all_finite_u(guess) ? guess : U(d.u_ref[k]), lo_of(d, k), hi_of(d, k));
    }
    StateMultipliers<D>& y = sol->y;
    for (int k = 0; k < N; ++k) {
      if (!sol->valid || !all_finite_x(y.hi[k]) || !all_finite_x(y.lo[k])) {
        y.hi[k].setZero();
        y.lo[k].setZero();
      }
      y.hi[k] = y.hi[k].cwiseMax(R(0)).cwiseMin(s.state_multiplier_max);
      y.lo[k] = y.lo[k].cwiseMax(R(0)).cwiseMin(s.state_multiplier_max);
    }
    w->xbar = &sol->x;
    w->y = &sol->y;
    w->rho = R(2) * s.state_penalty;
    real_t cost = 0, merit = 0;
    if (!rollout(p, d, s, y, sol->u, &sol->x, &w->A, &w->B, &cost, &merit)) {
      sol->valid = false;
      return st;
    }
    linearise_cost(p, d, sol->u, sol->x, w);

    real_t lambda = sol->valid ? sol->lambda : R(0);
    if (!(lambda >= R(0)) || !std::isfinite(lambda)) lambda = 0;
    real_t rho = 0;
    int qp_left = s.max_qp_iterations;
    // Levenberg-Marquardt damping: Gauss-Newton steps are too long where the residuals are
    // large (start-up, tens of metres); mu grows when the line search has to cut the step and
    // shrinks when the full step is accepted. It does not change the fixed point (du = 0).
    const real_t mu0 = R(2) * d.r.maxCoeff();
    w->mu = 0;
    bool converged = false;
    bool relaxed = false;
    bool last_qp_exact = false;
    real_t last_step = 0;
    // Step tolerance relative to the input box (forces ~500 N, velocities ~2 m/s).
    const real_t step_tol = s.step_tol * std::fmax(R(1), d.u_hi.cwiseAbs().maxCoeff());
    for (int it = 0; it < s.max_sqp_iterations; ++it) {
      st.sqp_iterations = static_cast<std::uint16_t>(it + 1);
      for (int k = 0; k < N; ++k) {
        w->dlo[k] = lo_of(d, k) - sol->u[k];
        w->dhi[k] = hi_of(d, k) - sol->u[k];
        w->du[k].setZero();
      }
      bool qp_relaxed = false;
      bool exact = false;
      if (!solve_qp(d, s, sol->u[0], &lambda, &qp_left, w, &exact, &qp_relaxed)) break;
      last_qp_exact = exact;
      relaxed = qp_relaxed;
      real_t step = 0;
      for (int k = 0; k < N; ++k) step = std::fmax(step, w->du[k].cwiseAbs().maxCoeff());
      if (exact && step <= step_tol) {
        last_step = step;
        // Stationary for these multipliers: converged if they are consistent with the states
        // (primal-dual residual), else a first-order multiplier update and another iteration.
        if (update_multipliers(d, s, sol->x, &y) <= s.state_tol) {
          converged = true;
          break;
        }
        merit = cost + box_value(d, s, y, sol->x);
        linearise_cost(p, d, sol->u, sol->x, w);
        continue;
      }
      // Exact-penalty merit: rho > lambda makes the QP step a descent direction.
      if (R(2) * lambda > rho) rho = R(2) * lambda;
      const real_t b_eff = effective_b(d);
      const real_t viol0 = std::fmax(R(0), d.a.dot(sol->u[0]) - b_eff);
      cost_gradient(d, w);
      real_t dir = 0;
      for (int k = 0; k < N; ++k) dir += w->grad[k].dot(w->du[k]);
      dir -= rho * viol0;
      const real_t phi0 = merit + rho * viol0;
      real_t alpha = 1;
      bool accepted = false;
      real_t cost_trial = 0, merit_trial = 0;
      for (int ls = 0; ls <= s.max_line_search; ++ls) {
        for (int k = 0; k < N; ++k) w->u_trial[k] = sol->u[k] + alpha * w->du[k];
        // The full step (usually accepted) is rolled out with its Jacobians; shorter trials
        // without, and the one accepted is linearised below.
        const bool jac = ls == 0;
        if (rollout(p, d, s, y, w->u_trial, &w->x_trial, jac ? &w->A_trial : nullptr,
                    jac ? &w->B_trial : nullptr, &cost_trial, &merit_trial)) {
          const real_t viol = std::fmax(R(0), d.a.dot(w->u_trial[0]) - b_eff);
          const real_t phi = merit_trial + rho * viol;
          if (phi <= phi0 + R(1e-4) * alpha * std::fmin(dir, R(0))) {
            accepted = true;
            break;
          }
        }
        alpha *= R(0.5);
      }
      if (!accepted) break;  // no decrease along a descent direction: rounding floor reached
      sol->u = w->u_trial;
      if (alpha == R(1)) {
        sol->x = w->x_trial;
        w->A = w->A_trial;
        w->B = w->B_trial;
      } else if (!rollout(p, d, s, y, sol->u, &sol->x, &w->A, &w->B, &cost_trial, &merit_trial)) {
        break;
      }
      last_step = alpha * step;
      // First-order multiplier update at the new iterate (the merit of the next iteration is
      // the augmented Lagrangian with the new multipliers).
      const real_t resid = update_multipliers(d, s, sol->x, &y);
      cost = cost_trial;
      merit = resid > R(0) ? cost + box_value(d, s, y, sol->x) : merit_trial;
      linearise_cost(p, d, sol->u, sol->x, w);
      if (alpha < R(1)) {
        w->mu = w->mu > R(0) ? R(4) * w->mu : mu0;
      } else {
        w->mu = w->mu > R(1e-6) * mu0 ? R(0.25) * w->mu : R(0);
      }
      if (exact && alpha == R(1) && last_step <= step_tol && resid <= s.state_tol) {
        converged = true;
        break;
      }
    }

    // KKT residuals of the last iterate (before the safeguard projection below).
    cost_gradient(d, w);
    real_t stat = 0;
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < NU; ++i) {
        real_t g = w->grad[k][i] + (k == 0 ? lambda * d.a[i] : R(0));
        if (sol->u[k][i] <= lo_of(d, k)[i]) g = std::fmin(g, R(0));
        if (sol->u[k][i] >= hi_of(d, k)[i]) g = std::fmax(g, R(0));
        if (k == 0 && relaxed && d.a[i] != R(0)) g = 0;  // component fixed by the relaxation
        stat = std::fmax(stat, std::fabs(g));
      }
    }
    st.kkt_stationarity = stat;
    const real_t resid = state_residual(d, s, sol->x, y);
    // Near the optimum the merit's decrease can fall below rounding before the step does
    // (the line search then stops the loop). If the last QP was solved exactly, the projected
    // Lagrangian gradient is at its tolerance and the multipliers are consistent, that iterate
    // is a KKT point.
    const real_t gscale = (R(1) + std::fabs(merit)) / d.u_hi.cwiseAbs().minCoeff();
    if (!converged && last_qp_exact && stat <= s.kkt_tol * gscale && resid <= s.state_tol) {
      converged = true;
    }

    // Safeguard: the first input satisfies box and halfspace exactly, whenever we stopped.
    const BoxHalfspaceProjection<NU> pr =
        project_box_halfspace<NU>(sol->u[0], d.u0_lo, d.u0_hi, d.a, d.b);
    if (!pr.feasible) relaxed = true;
    if ((pr.u - sol->u[0]).cwiseAbs().maxCoeff() > R(0)) {
      sol->u[0] = pr.u;
      if (!rollout(p, d, s, y, sol->u, &sol->x, nullptr, nullptr, &cost, &merit)) {
        sol->valid = false;
        return st;
      }
    }
    st.kkt_complementarity = std::fabs(lambda * (d.a.dot(sol->u[0]) - d.b));
    st.halfspace_violation = std::fmax(R(0), d.a.dot(sol->u[0]) - d.b);
    st.state_violation = state_violation(d, sol->x);
    st.state_residual = resid;
    st.cost = cost;
    st.lambda = lambda;
    st.last_step = last_step;
    st.qp_iterations = static_cast<std::uint16_t>(s.max_qp_iterations - qp_left);
    if (relaxed) {
      st.status = SolverStatus::kInfeasibleRelaxed;
    } else if (!converged) {
      st.status = SolverStatus::kIterationCap;
    } else {
      st.status = state_box_capped(d, s, sol->x, y) ? SolverStatus::kStateBoxRelaxed
                                                    : SolverStatus::kConverged;
    }
    sol->lambda = lambda;
    sol->valid = true;
    return st;
  }

  // NLP cost of an input trajectory and its predicted states (used by tests and the IPOPT
  // cross-check; the state box is a constraint there, not part of the cost).
  static bool evaluate(const P& p, const OcpData<D>& d, const SolverSettings& s, const UTraj& u,
                       XTraj* x, real_t* cost) {
    StateMultipliers<D> zero;
    for (int k = 0; k < N; ++k) {
      zero.hi[k].setZero();
      zero.lo[k].setZero();
    }
    real_t merit = 0;
    return rollout(p, d, s, zero, u, x, nullptr, nullptr, cost, &merit);
  }

  // Largest state-box violation of x_1..x_N (0 when all are inside).
  static real_t state_violation(const OcpData<D>& d, const XTraj& x) {
    real_t v = 0;
    for (int k = 1; k <= N; ++k) {
      v = std::fmax(v, (x[k] - xhi_of(d, k)).cwiseMax(xlo_of(d, k) - x[k]).maxCoeff());
    }
    return v;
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

  // Minimiser of the QP on the face where w->fixed components are held at their values in
  // w->du (Riccati recursion, masked); result in w->du_newton, the lambda slope of u_0 in
  // w->w_lambda[0] (the rest: lambda_path).
  // Public for the factor-reuse test.
  static bool riccati(const OcpData<D>& d, real_t lambda, OcpWorkspace<D>* w) {
    // The backward sweep starts at the highest stage whose data changed since the last
    // factorisation of this QP (its input face or its state face; the terminal stage's state
    // face counts for stage N - 1): the stages above it keep their factors, bit for bit.
    // Stage 0 is always redone (lambda enters there).
    int top = N - 1;
    if (w->fact_valid) {
      top = w->face_top < N - 1 ? w->face_top : N - 1;
      for (int k = N - 1; k > top && k > 0; --k) {
        if (input_face_changed(*w, k)) top = k;
      }
      if (top < 0) top = 0;
    }
    w->face_top = -1;
    w->fact_valid = false;  // until this sweep has finished
    MXX P;
    X p;
    if (top == N - 1) {
      P = w->qd[N].asDiagonal();
      p = w->qg[N];
    } else {
      P = w->P_fact[top];  // P_{top+1}
      p = w->p_fact[top];
    }
    const U hu = R(2) * d.r + U::Constant(w->mu);
    for (int k = top; k >= 0; --k) {
      for (int i = 0; i < NU; ++i) w->face_fact[k][i] = input_face_of(*w, k, i);
      const MXX& A = w->A[k];
      const MXU& B = w->B[k];
      MUX btp;
      btp.noalias() = B.transpose() * P;
      MUU huu = hu.asDiagonal();
      huu.noalias() += btp * B;
      MUX hux;
      hux.noalias() = btp * A;
      U h = w->rg[k];
      h.noalias() += B.transpose() * p;
      if (k == 0) h += lambda * d.a;

      MUU hm = huu;
      U rhs = -h;
      MUX rhs_x = -hux;
      const std::array<bool, NU>& fx = w->fixed[k];
      for (int i = 0; i < NU; ++i) {
        if (!fx[i]) continue;
        const real_t c = w->fix_value[k][i];
        for (int j = 0; j < NU; ++j) {
          if (!fx[j]) rhs[j] -= huu(j, i) * c;
        }
      }
      for (int i = 0; i < NU; ++i) {
        if (!fx[i]) continue;
        hm.row(i).setZero();
        hm.col(i).setZero();
        hm(i, i) = R(1);
        rhs[i] = w->fix_value[k][i];
        rhs_x.row(i).setZero();
      }
      U inv_diag;
      if (!cholesky_in_place<NU>(&hm, &inv_diag)) return false;
      // One solve for the feedback and the feed-forward (and at k = 0 the lambda slope).
      Eigen::Matrix<real_t, NU, NX + 2> sol_rhs;
      sol_rhs.template leftCols<NX>() = rhs_x;
      sol_rhs.col(NX) = rhs;
      if (k == 0) {
        sol_rhs.col(NX + 1) = -d.a;
        for (int i = 0; i < NU; ++i) {
          if (fx[i]) sol_rhs(i, NX + 1) = 0;
        }
      }
      if (k == 0) {
        cholesky_solve<NU, NX + 2>(hm, inv_diag, &sol_rhs);
      } else {
        cholesky_solve<NU, NX + 2, NX + 1>(hm, inv_diag, &sol_rhs);
      }
      w->K[k] = sol_rhs.template leftCols<NX>();
      w->kff[k] = sol_rhs.col(NX);
      if (k == 0) {
        w->w_lambda[0] = sol_rhs.col(NX + 1);
        break;
      }
      const MUX& K = w->K[k];
      const U& kf = w->kff[k];
      // Value function of the policy u = K x + kff: Q + A'PA + K'huu K + K'hux + hux'K and
      // q + A'p + hux'kff + K'(h + huu kff). On a stage with no held input K and kff are the
      // unconstrained minimisers (huu K = -hux, huu kff = -h) and this collapses to
      // Q + A'PA + hux'K, q + A'p + hux'kff (two products fewer). With held inputs the same
      // identities hold on the free rows (the held rows of K are zero), so the collapsed form
      // is exact there too, but it is first-order sensitive to rounding in K (P is a difference
      // of nearly equal terms when R is small): in float it left a stationarity residual of
      // 1.15x the KKT test's tolerance, so float keeps the general (Joseph-like, second-order)
      // form on such stages; double uses the collapsed one (three 5x5 products fewer, -15 %
      // on the worst instance; docs/solver.md).
      MXX pa;
      pa.noalias() = P * A;
      MXX pn = w->qd[k].asDiagonal();
      pn.noalias() += A.transpose() * pa;
      X pv = w->qg[k];
      pv.noalias() += A.transpose() * p;
      pv.noalias() += hux.transpose() * kf;
      bool any_fixed = false;
      for (int i = 0; i < NU; ++i) any_fixed = any_fixed || fx[i];
      if (kJosephOnHeldStages && any_fixed) {
        MUX hk;
        hk.noalias() = huu * K;
        pn.noalias() += K.transpose() * hk;
        MXX cross;
        cross.noalias() = K.transpose() * hux;
        pn += cross + cross.transpose();
        U t = h;
        t.noalias() += huu * kf;
        pv.noalias() += K.transpose() * t;
      } else {
        pn.noalias() += hux.transpose() * K;
      }
      P = R(0.5) * (pn + pn.transpose());
      p = pv;
      w->P_fact[k - 1] = P;
      w->p_fact[k - 1] = p;
    }
    X dx = X::Zero();
    for (int k = 0; k < N; ++k) {
      w->du_newton[k] = w->kff[k];
      w->du_newton[k].noalias() += w->K[k] * dx;
      X nx;
      nx.noalias() = w->A[k] * dx + w->B[k] * w->du_newton[k];
      dx = nx;
    }
    for (int k = 0; k < N; ++k) {
      if (!all_finite_u(w->du_newton[k])) return false;
    }
    w->fact_valid = true;
    return true;
  }

 private:
  // The lambda slope of the whole face solution, w_lambda[1..N-1], propagated forward from
  // w_lambda[0] with the last factorisation's gains (only needed when the face was solved
  // exactly, so riccati leaves it to the caller).
  static void lambda_path(OcpWorkspace<D>* w) {
    X ds = X::Zero();
    for (int k = 0; k < N; ++k) {
      if (k > 0) w->w_lambda[k].noalias() = w->K[k] * ds;
      X ns;
      ns.noalias() = w->A[k] * ds + w->B[k] * w->w_lambda[k];
      ds = ns;
    }
  }

  // Input i of stage k: 0 free, 1 held at its lower bound, 2 held at its upper bound (a held
  // input's value is always one of the two bounds dlo, dhi; with dlo == dhi either code is
  // the same value).
  static std::uint8_t input_face_of(const OcpWorkspace<D>& w, int k, int i) {
    if (!w.fixed[k][i]) return 0;
    return w.fix_value[k][i] == w.dhi[k][i] ? 2 : 1;
  }

  // Whether stage k's input face differs from the one it was last factorised on.
  static bool input_face_changed(const OcpWorkspace<D>& w, int k) {
    for (int i = 0; i < NU; ++i) {
      if (input_face_of(w, k, i) != w.face_fact[k][i]) return true;
    }
    return false;
  }

  // Gradient of the NLP cost at the current iterate (the QP gradient at du = 0, lambda = 0).
  static void cost_gradient(const OcpData<D>& d, OcpWorkspace<D>* w) {
    for (int k = 0; k < N; ++k) w->du_trial[k].setZero();
    gradient(d, *w, R(0), w->du_trial, &w->grad, &w->dx);
  }

  static bool all_finite_u(const U& u) {
    for (int i = 0; i < NU; ++i) {
      if (!std::isfinite(u[i])) return false;
    }
    return true;
  }
  static bool all_finite_x(const X& x) {
    for (int i = 0; i < NX; ++i) {
      if (!std::isfinite(x[i])) return false;
    }
    return true;
  }
  static bool data_finite(const OcpData<D>& d) {
    if (!all_finite_x(d.x0) || !all_finite_u(d.r) || !all_finite_u(d.u_lo) ||
        !all_finite_u(d.u_hi) || !all_finite_u(d.u0_lo) || !all_finite_u(d.u0_hi) ||
        !all_finite_u(d.a) || !std::isfinite(d.b)) {
      return false;
    }
    for (int k = 0; k < N; ++k) {
      if (!all_finite_u(d.u_ref[k])) return false;
    }
    for (int i = 0; i < NX; ++i) {
      if (std::isnan(d.x_lo[i]) || std::isnan(d.x_hi[i])) return false;
      if (std::isnan(d.x1_lo[i]) || std::isnan(d.x1_hi[i])) return false;
    }
    for (int i = 0; i < NU; ++i) {
      if (!(d.u_lo[i] <= d.u_hi[i]) || !(d.r[i] > R(0))) return false;
      if (!(d.u_lo[i] <= d.u0_lo[i] && d.u0_lo[i] <= d.u0_hi[i] && d.u0_hi[i] <= d.u_hi[i])) {
        return false;
      }
    }
    return true;
  }

  // b, or the best the box can do when box and halfspace do not intersect.
  static real_t effective_b(const OcpData<D>& d) {
    return std::fmax(d.b, box_min_dot<NU>(d.a, d.u0_lo, d.u0_hi));
  }

  // State box of x_k (x_1 has its own).
  static const X& xlo_of(const OcpData<D>& d, int k) { return k == 1 ? d.x1_lo : d.x_lo; }
  static const X& xhi_of(const OcpData<D>& d, int k) { return k == 1 ? d.x1_hi : d.x_hi; }

  // Input box of stage k (the first input has its own).
  static const U& lo_of(const OcpData<D>& d, int k) { return k == 0 ? d.u0_lo : d.u_lo; }
  static const U& hi_of(const OcpData<D>& d, int k) { return k == 0 ? d.u0_hi : d.u_hi; }

  static bool settings_valid(const SolverSettings& s) {
    return s.state_penalty > R(0) && s.state_multiplier_max >= R(0) && s.state_tol > R(0);
  }

  // Augmented-Lagrangian term of one stage's state box (PHR form, rho = 2 state_penalty):
  //   sum_i [max(0, y_i + rho g_i)^2 - y_i^2] / (2 rho)  for g = x - x_hi and g = x_lo - x,
  // its gradient and Gauss-Newton Hessian diagonal added in place. With y = 0 it is the
  // quadratic penalty state_penalty * violation^2; at the optimal multipliers its minimiser is
  // the hard-constrained one (exact), and a multiplier held at its cap y_max makes it an exact
  // L1 penalty of weight y_max plus the quadratic.
  static real_t box_stage(const OcpData<D>& d, const SolverSettings& s, int k, const X& yh,
                          const X& yl, const X& x, X* grad, X* hess) {
    const real_t rho = R(2) * s.state_penalty;
    const real_t inv2rho = R(1) / (R(2) * rho);
    real_t v = 0;
    for (int i = 0; i < NX; ++i) {
      if (xhi_of(d, k)[i] < std::numeric_limits<real_t>::infinity()) {
        const real_t t = yh[i] + rho * (x[i] - xhi_of(d, k)[i]);
        if (t > R(0)) {
          v += (t * t - yh[i] * yh[i]) * inv2rho;
          if (grad != nullptr) (*grad)[i] += t;
          if (hess != nullptr) (*hess)[i] += rho;
        } else {
          v -= yh[i] * yh[i] * inv2rho;
        }
      }
      if (xlo_of(d, k)[i] > -std::numeric_limits<real_t>::infinity()) {
        const real_t t = yl[i] + rho * (xlo_of(d, k)[i] - x[i]);
        if (t > R(0)) {
          v += (t * t - yl[i] * yl[i]) * inv2rho;
          if (grad != nullptr) (*grad)[i] -= t;
          if (hess != nullptr) (*hess)[i] += rho;
        } else {
          v -= yl[i] * yl[i] * inv2rho;
        }
      }
    }
    return v;
  }

  static real_t box_value(const OcpData<D>& d, const SolverSettings& s,
                          const StateMultipliers<D>& y, const XTraj& x) {
    real_t v = 0;
    for (int k = 1; k <= N; ++k)
      v += box_stage(d, s, k, y.hi[k - 1], y.lo[k - 1], x[k], nullptr, nullptr);
    return v;
  }

  // Residual of one multiplier: |P(y + rho g) - y| / rho, relative to 1 + |bound| (zero iff
  // g <= 0 with y = 0, or g = 0 with y > 0, or y at its cap with g > 0).
  static real_t multiplier_step(const SolverSettings& s, real_t y, real_t g, real_t bound,
                                real_t* y_new) {
    const real_t rho = R(2) * s.state_penalty;
    *y_new = clamp_r(y + rho * g, R(0), s.state_multiplier_max);
    return std::fabs(*y_new - y) / rho / (R(1) + std::fabs(bound));
  }

  template <bool kUpdate>
  static real_t multipliers_pass(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                                 StateMultipliers<D>* y) {
    real_t r = 0;
    for (int k = 1; k <= N; ++k) {
      X& yh = y->hi[k - 1];
      X& yl = y->lo[k - 1];
      for (int i = 0; i < NX; ++i) {
        real_t yn = 0;
        if (xhi_of(d, k)[i] < std::numeric_limits<real_t>::infinity()) {
          r = std::fmax(r,
                        multiplier_step(s, yh[i], x[k][i] - xhi_of(d, k)[i], xhi_of(d, k)[i], &yn));
          if (kUpdate) yh[i] = yn;
        }
        if (xlo_of(d, k)[i] > -std::numeric_limits<real_t>::infinity()) {
          r = std::fmax(r,
                        multiplier_step(s, yl[i], xlo_of(d, k)[i] - x[k][i], xlo_of(d, k)[i], &yn));
          if (kUpdate) yl[i] = yn;
        }
      }
    }
    return r;
  }

  // First-order update y <- P(y + rho g); returns the residual before the update.
  static real_t update_multipliers(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                                   StateMultipliers<D>* y) {
    return multipliers_pass<true>(d, s, x, y);
  }

  static real_t state_residual(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                               const StateMultipliers<D>& y) {
    StateMultipliers<D> copy = y;
    return multipliers_pass<false>(d, s, x, &copy);
  }

  // A violated box component whose multiplier sits at the cap: the box cannot be met.
  static bool state_box_capped(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                               const StateMultipliers<D>& y) {
    const real_t tol = s.state_tol;
    for (int k = 1; k <= N; ++k) {
      for (int i = 0; i < NX; ++i) {
        const real_t scale_hi = R(1) + std::fabs(xhi_of(d, k)[i]);
        const real_t scale_lo = R(1) + std::fabs(xlo_of(d, k)[i]);
        if (y.hi[k - 1][i] >= s.state_multiplier_max &&
            x[k][i] - xhi_of(d, k)[i] > tol * scale_hi) {
          return true;
        }
        if (y.lo[k - 1][i] >= s.state_multiplier_max &&
            xlo_of(d, k)[i] - x[k][i] > tol * scale_lo) {
          return true;
        }
      }
    }
    return false;
  }

  // Rollout of u from x0: states, Jacobians (if A, B non-null), the NLP cost J and the merit
  // J + augmented-Lagrangian box terms at multipliers y.
  static bool rollout(const P& p, const OcpData<D>& d, const SolverSettings& s,
                      const StateMultipliers<D>& y, const UTraj& u, XTraj* x, std::array<MXX, N>* A,
                      std::array<MXU, N>* B, real_t* cost, real_t* merit) {
    (*x)[0] = d.x0;
    real_t c = 0, box = 0;
    for (int k = 0; k < N; ++k) {
      if (!p.step(k, (*x)[k], u[k], &(*x)[k + 1], A ? &(*A)[k] : nullptr, B ? &(*B)[k] : nullptr)) {
        return false;
      }
      const U du = u[k] - d.u_ref[k];
      c += du.dot(d.r.cwiseProduct(du));
      c += p.state_cost(k + 1, (*x)[k + 1], nullptr, nullptr);
      box += box_stage(d, s, k + 1, y.hi[k], y.lo[k], (*x)[k + 1], nullptr, nullptr);
    }
    *cost = c;
    *merit = c + box;
    return std::isfinite(*merit) && all_finite_x((*x)[N]);
  }

  // Gauss-Newton model of the cost at (u, x); the state-box terms use the multipliers and the
  // linearisation point the workspace points to (w->y, w->xbar).
  static void linearise_cost(const P& p, const OcpData<D>& d, const UTraj& u, const XTraj& x,
                             OcpWorkspace<D>* w) {
    for (int k = 0; k < N; ++k) w->rg[k] = R(2) * d.r.cwiseProduct(u[k] - d.u_ref[k]);
    for (int k = 0; k <= N; ++k) {
      w->qg_t[k].setZero();
      w->qd_t[k].setZero();
      if (k > 0) p.state_cost(k, x[k], &w->qg_t[k], &w->qd_t[k]);
      w->dx[k].setZero();
    }
    set_state_face(d, w->dx, w);
  }

  // The QP models each state-box term exactly: on the linearised states xbar + dx it is the
  // piecewise quadratic max(0, y + rho g)^2 / (2 rho). Its piece is fixed by the state face
  // (which components have y + rho g > 0 at dx); this sets the face at dx and the quadratic
  // model qd, qg of that piece, and says whether the face changed. Semi-smooth Newton: the QP
  // iterates until a full Newton step keeps both the input face and the state face.
  static bool set_state_face(const OcpData<D>& d, const XTraj& dx, OcpWorkspace<D>* w) {
    const real_t rho = w->rho;
    const XTraj& xb = *w->xbar;
    const StateMultipliers<D>& y = *w->y;
    bool changed = false;
    for (int i = 0; i < NX; ++i) {
      w->box_hi_on[0][i] = false;
      w->box_lo_on[0][i] = false;
    }
    w->qd[0] = w->qd_t[0];
    w->qg[0] = w->qg_t[0];
    for (int k = 1; k <= N; ++k) {
      X qd = w->qd_t[k];
      X qg = w->qg_t[k];
      for (int i = 0; i < NX; ++i) {
        bool hi_on = false, lo_on = false;
        if (xhi_of(d, k)[i] < std::numeric_limits<real_t>::infinity()) {
          const real_t t0 = y.hi[k - 1][i] + rho * (xb[k][i] - xhi_of(d, k)[i]);
          hi_on = t0 + rho * dx[k][i] > R(0);
          if (hi_on) {
            qd[i] += rho;
            qg[i] += t0;
          }
        }
        if (xlo_of(d, k)[i] > -std::numeric_limits<real_t>::infinity()) {
          const real_t t0 = y.lo[k - 1][i] + rho * (xlo_of(d, k)[i] - xb[k][i]);
          lo_on = t0 - rho * dx[k][i] > R(0);
          if (lo_on) {
            qd[i] += rho;
            qg[i] -= t0;
          }
        }
        if (hi_on != w->box_hi_on[k][i] || lo_on != w->box_lo_on[k][i]) {
          changed = true;
          if (k > w->face_top) w->face_top = k;
        }
        w->box_hi_on[k][i] = hi_on;
        w->box_lo_on[k][i] = lo_on;
      }
      w->qd[k] = qd;
      w->qg[k] = qg;
    }
    return changed;
  }

  // Derivative of the state-box terms at xbar_k + dx_k (exact, whatever the face).
  static X box_derivative(const OcpData<D>& d, const OcpWorkspace<D>& w, int k, const X& dx) {
    X g = X::Zero();
    const X& xb = (*w.xbar)[k];
    for (int i = 0; i < NX; ++i) {
      if (xhi_of(d, k)[i] < std::numeric_limits<real_t>::infinity()) {
        const real_t t = (*w.y).hi[k - 1][i] + w.rho * (xb[i] + dx[i] - xhi_of(d, k)[i]);
        if (t > R(0)) g[i] += t;
      }
      if (xlo_of(d, k)[i] > -std::numeric_limits<real_t>::infinity()) {
        const real_t t = (*w.y).lo[k - 1][i] + w.rho * (xlo_of(d, k)[i] - xb[i] - dx[i]);
        if (t > R(0)) g[i] -= t;
      }
    }
    return g;
  }

  // Value of the state-box terms at xbar_k + dx_k (without the constant -y^2 / (2 rho)).
  static real_t box_model_value(const OcpData<D>& d, const OcpWorkspace<D>& w, int k, const X& dx) {
    real_t v = 0;
    const X& xb = (*w.xbar)[k];
    const real_t inv2rho = R(1) / (R(2) * w.rho);
    for (int i = 0; i < NX; ++i) {
      if (xhi_of(d, k)[i] < std::numeric_limits<real_t>::infinity()) {
        const real_t t = (*w.y).hi[k - 1][i] + w.rho * (xb[i] + dx[i] - xhi_of(d, k)[i]);
        if (t > R(0)) v += t * t * inv2rho;
      }
      if (xlo_of(d, k)[i] > -std::numeric_limits<real_t>::infinity()) {
        const real_t t = (*w.y).lo[k - 1][i] + w.rho * (xlo_of(d, k)[i] - xb[i] - dx[i]);
        if (t > R(0)) v += t * t * inv2rho;
      }
    }
    return v;
  }

  // Gradient of the QP objective at du (plus lambda a on u_0), by one adjoint sweep.
  static void gradient(const OcpData<D>& d, const OcpWorkspace<D>& w, real_t lambda,
                       const UTraj& du, UTraj* g, XTraj* dx) {
    (*dx)[0].setZero();
    for (int k = 0; k < N; ++k) (*dx)[k + 1].noalias() = w.A[k] * (*dx)[k] + w.B[k] * du[k];
    X mu = w.qd_t[N].cwiseProduct((*dx)[N]) + w.qg_t[N] + box_derivative(d, w, N, (*dx)[N]);
    for (int k = N - 1; k >= 0; --k) {
      (*g)[k] = (R(2) * d.r + U::Constant(w.mu)).cwiseProduct(du[k]) + w.rg[k];
      (*g)[k].noalias() += w.B[k].transpose() * mu;
      if (k == 0) {
        (*g)[k] += lambda * d.a;
      } else {
        X mu_prev =
            w.qd_t[k].cwiseProduct((*dx)[k]) + w.qg_t[k] + box_derivative(d, w, k, (*dx)[k]);
        mu_prev.noalias() += w.A[k].transpose() * mu;
        mu = mu_prev;
      }
    }
  }

  static real_t qp_value(const OcpData<D>& d, const OcpWorkspace<D>& w, real_t lambda,
                         const UTraj& du) {
    X dx = X::Zero();
    real_t v = lambda * d.a.dot(du[0]);
    for (int k = 0; k < N; ++k) {
      v += du[k].dot((d.r + U::Constant(R(0.5) * w.mu)).cwiseProduct(du[k])) + w.rg[k].dot(du[k]);
      X next;
      next.noalias() = w.A[k] * dx + w.B[k] * du[k];
      dx = next;
      v += R(0.5) * dx.dot(w.qd_t[k + 1].cwiseProduct(dx)) + w.qg_t[k + 1].dot(dx);
      v += box_model_value(d, w, k + 1, dx);
    }
    return v;
  }

  // Projected Newton on the box for fixed lambda. Returns true when w->du is the exact box-QP
  // minimiser (a full Newton step that kept its face), false at the cap or on failure.
  // on_face_newton: w->du is already the Newton point of the current face for this lambda
  // (the affine update below), so an unchanged face needs no new factorisation.
  static bool box_qp(const OcpData<D>& d, const SolverSettings& s, real_t lambda, int* left,
                     OcpWorkspace<D>* w, bool* failed, bool on_face_newton = false) {
    bool full_prev = on_face_newton;
    std::array<std::array<bool, NU>, N> fixed_prev = w->fixed;
    for (int guard = 0; guard <= s.max_qp_iterations; ++guard) {
      gradient(d, *w, lambda, w->du, &w->grad, &w->dx);
      // The state-box piece at the current point (the Newton step below minimises it).
      const bool state_face_changed = set_state_face(d, w->dx, w);
      // Bertsekas' epsilon-active set: inputs within eps of a bound that the gradient pushes
      // against are held on that bound; eps shrinks with the projected-gradient norm, so at
      // the solution only the truly active bounds are held.
      real_t pg = 0;
      for (int k = 0; k < N; ++k) {
        const U z = clip_box<NU>(U(w->du[k] - w->grad[k]), w->dlo[k], w->dhi[k]);
        pg = std::fmax(pg, (z - w->du[k]).cwiseAbs().maxCoeff());
      }
      bool same = true;
      bool on_bounds = true;
      for (int k = 0; k < N; ++k) {
        for (int i = 0; i < NU; ++i) {
          const real_t g = w->grad[k][i];
          const real_t x = w->du[k][i];
          const real_t lo = w->dlo[k][i], hi = w->dhi[k][i];
          const real_t eps = std::fmin(pg, R(1e-3) * (hi - lo));
          const bool at_lo = x <= lo + eps && g > R(0);
          const bool at_hi = x >= hi - eps && g < R(0);
          const bool f = at_lo || at_hi || lo == hi;
          w->fixed[k][i] = f;
          w->fix_value[k][i] = at_hi ? hi : lo;
          if (f && x != w->fix_value[k][i]) on_bounds = false;
          if (f != fixed_prev[k][i]) same = false;
        }
      }
      if (full_prev && same && on_bounds && !state_face_changed) return true;
      if (*left <= 0) return false;
      --*left;
      if (!riccati(d, lambda, w)) {
        *failed = true;
        return false;
      }
      // A free input sitting on its bound whose Newton step points out of the box would be
      // clipped on the arc, which can destroy descent: hold it too and recompute the step.
      for (int refine = 0; refine<N * NU&& * left> 0; ++refine) {
        bool blocked = false;
        for (int k = 0; k < N; ++k) {
          for (int i = 0; i < NU; ++i) {
            if (w->fixed[k][i]) continue;
            const real_t x = w->du[k][i];
            const real_t v = w->du_newton[k][i];
            if ((x <= w->dlo[k][i] && v < x) || (x >= w->dhi[k][i] && v > x)) {
              w->fixed[k][i] = true;
              w->fix_value[k][i] = x <= w->dlo[k][i] ? w->dlo[k][i] : w->dhi[k][i];
              blocked = true;
            }
          }
        }
        if (!blocked) break;
        --*left;
        if (!riccati(d, lambda, w)) {
          *failed = true;
          return false;
        }
      }
      fixed_prev = w->fixed;
      bool inside = true;
      for (int k = 0; k < N && inside; ++k) {
        for (int i = 0; i < NU; ++i) {
          const real_t v = w->du_newton[k][i];
          if (v < w->dlo[k][i] || v > w->dhi[k][i]) {
            inside = false;
            break;
          }
        }
      }
      if (inside) {
        w->du = w->du_newton;
        full_prev = true;
        continue;
      }
      full_prev = false;
      const real_t q0 = qp_value(d, *w, lambda, w->du);
      real_t alpha = 1;
      bool moved = false;
      for (int ls = 0; ls <= s.max_line_search; ++ls) {
        real_t decrease = 0;
        for (int k = 0; k < N; ++k) {
          const U z = w->du[k] + alpha * (w->du_newton[k] - w->du[k]);
          w->du_trial[k] = clip_box<NU>(z, w->dlo[k], w->dhi[k]);
          decrease += w->grad[k].dot(w->du_trial[k] - w->du[k]);
        }
        const real_t q = qp_value(d, *w, lambda, w->du_trial);
        if (q <= q0 + R(1e-4) * decrease) {
          moved = true;
          break;
        }
        alpha *= R(0.5);
      }
      if (!moved) return false;
      w->du = w->du_trial;
    }
    return false;
  }

  // The QP with the halfspace a^T (u0 + du0) <= b, lambda by a safeguarded exact Newton.
  static bool solve_qp(const OcpData<D>& d, const SolverSettings& s, const U& u0, real_t* lambda,
                       int* left, OcpWorkspace<D>* w, bool* exact, bool* relaxed) {
    *exact = false;
    *relaxed = false;
    w->fact_valid = false;  // new linearisation: every stage is factorised afresh
    real_t bq = d.b - d.a.dot(u0);
    const real_t tol = s.halfspace_tol * (R(1) + std::fabs(d.b));
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < NU; ++i) w->fixed[k][i] = false;
    }
    if (box_min_dot<NU>(d.a, d.u0_lo, d.u0_hi) > d.b) {
      // No box point satisfies the halfspace: hold u0 at the box corner minimising a^T u0 and
      // drop the halfspace (the relaxation the status reports).
      *relaxed = true;
      for (int i = 0; i < NU; ++i) {
        if (d.a[i] > R(0)) w->dhi[0][i] = w->dlo[0][i];
        if (d.a[i] < R(0)) w->dlo[0][i] = w->dhi[0][i];
        w->du[0][i] = clamp_r(w->du[0][i], w->dlo[0][i], w->dhi[0][i]);
      }
      *lambda = 0;
      bool failed = false;
      *exact = box_qp(d, s, R(0), left, w, &failed);
      return !failed;
    }
    real_t lo = 0, hi = std::numeric_limits<real_t>::infinity();
    real_t lam = *lambda;
    bool zero_tried = lam == R(0);
    bool on_face_newton = false;
    for (int it = 0; it < 2 * s.max_qp_iterations + 2; ++it) {
      bool failed = false;
      const bool box_exact = box_qp(d, s, lam, left, w, &failed, on_face_newton);
      if (failed) return false;
      const real_t sv = d.a.dot(w->du[0]) - bq;
      if ((sv <= tol && lam == R(0)) || std::fabs(sv) <= tol) {
        *lambda = lam;
        *exact = box_exact;
        return true;
      }
      if (*left <= 0) break;
      if (sv > R(0)) {
        lo = lam;
      } else {
        hi = lam;
      }
      const real_t slope = d.a.dot(w->w_lambda[0]);
      real_t next = slope < R(0) ? lam - sv / slope : -R(1);
      const bool hi_finite = hi < std::numeric_limits<real_t>::infinity();
      if (!(next > lo) && lo == R(0) && !zero_tried) {
        next = 0;  // the warm multiplier was too large: the constraint may be inactive now
        zero_tried = true;
      } else if (!(next > lo) || (hi_finite && !(next < hi)) || !std::isfinite(next)) {
        next = hi_finite ? R(0.5) * (lo + hi) : R(2) * lo + R(1);
      }
      if (next < R(0)) next = 0;
      // On the face just solved exactly the minimiser is affine in lambda (slope w_lambda):
      // move there directly; box_qp then only checks that the face still holds.
      on_face_newton = box_exact;
      if (box_exact) {
        lambda_path(w);
        for (int k = 0; k < N; ++k) {
          w->du[k] =
              clip_box<NU>(U(w->du[k] + (next - lam) * w->w_lambda[k]), w->dlo[k], w->dhi[k]);
        }
      }
      lam = next;
    }
    *lambda = lam;
    return true;  // capped: not exact; the outer safeguard projection keeps u0 feasible
  }

  static real_t clamp_r(real_t x, real_t lo, real_t hi) { return x < lo ? lo : (x > hi ? hi : x); }
};

}  // namespace auv
