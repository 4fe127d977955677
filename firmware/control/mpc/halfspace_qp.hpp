// The Gauss-Newton QP with its one general constraint, the Lyapunov halfspace
// a^T (u_0 + du_0) <= b, on top of the box QP (box_qp.hpp). On a fixed face the box-QP
// solution is affine in the halfspace multiplier lambda and the same factorisation gives its
// slope (masked_riccati.hpp, lambda_path); lambda is updated by that exact Newton step inside
// a bisection bracket. So the halfspace is an exact constraint of the QP, not a penalty.
#pragma once

#include <cmath>
#include <limits>

#include "firmware/control/mpc/box_halfspace_projection.hpp"
#include "firmware/control/mpc/box_qp.hpp"
#include "firmware/control/mpc/masked_riccati.hpp"
#include "firmware/control/mpc/ocp_bounds.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/solver_settings.hpp"

namespace auv {

template <class D>
class HalfspaceQp {
 public:
  AUV_OCP_DIM_NAMES(D);
  using BoxQp = ProjectedNewtonBoxQp<D>;

  // Solves for w->du from w->du (the box dlo, dhi already set relative to the iterate, whose
  // first input is u0), warm-started at *lambda. *exact: the QP was solved exactly; *relaxed:
  // box and halfspace do not meet, the halfspace was dropped. False on a numerical failure.
  // *left counts the Riccati factorisations still allowed.
  static bool solve(const OcpData<D>& d, const SolverSettings& s, const U& u0, real_t* lambda,
                    int* left, OcpWorkspace<D>* w, bool* exact, bool* relaxed) {
    *exact = false;
    *relaxed = false;
    w->fact_valid = false;  // new linearisation: every stage is factorised afresh
    const real_t bq = d.b - d.a.dot(u0);
    const real_t tol = s.halfspace_tol * (R(1) + std::fabs(d.b));
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < NU; ++i) w->fixed[k][i] = false;
    }
    if (box_min_dot<NU>(d.a, d.u0_lo, d.u0_hi) > d.b) {
      *relaxed = true;
      *lambda = 0;
      return solve_relaxed(d, s, left, w, exact);
    }
    real_t lo = 0, hi = std::numeric_limits<real_t>::infinity();
    real_t lam = *lambda;
    bool zero_tried = lam == R(0);
    bool on_face_newton = false;
    for (int it = 0; it < 2 * s.max_qp_iterations + 2; ++it) {
      bool failed = false;
      const bool box_exact = BoxQp::solve(d, s, lam, left, w, &failed, on_face_newton);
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
      const real_t next = next_multiplier(d, *w, lam, sv, lo, hi, &zero_tried);
      // On the face just solved exactly the minimiser is affine in lambda (slope w_lambda):
      // move there directly; the box QP then only checks that the face still holds.
      on_face_newton = box_exact;
      if (box_exact) {
        MaskedRiccati<D>::lambda_path(w);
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

 private:
  // No box point satisfies the halfspace: hold u0 at the box corner minimising a^T u0 and drop
  // the halfspace (the relaxation the status reports).
  static bool solve_relaxed(const OcpData<D>& d, const SolverSettings& s, int* left,
                            OcpWorkspace<D>* w, bool* exact) {
    for (int i = 0; i < NU; ++i) {
      if (d.a[i] > R(0)) w->dhi[0][i] = w->dlo[0][i];
      if (d.a[i] < R(0)) w->dlo[0][i] = w->dhi[0][i];
      w->du[0][i] = clamp_scalar(w->du[0][i], w->dlo[0][i], w->dhi[0][i]);
    }
    bool failed = false;
    *exact = BoxQp::solve(d, s, R(0), left, w, &failed);
    return !failed;
  }

  // The next lambda from the halfspace value sv at lam: the Newton step along the face's slope
  // if it stays inside the bracket [lo, hi], else bisection (or doubling while hi is +inf);
  // once, a too-large warm multiplier is tried at 0 first (the constraint may be inactive).
  static real_t next_multiplier(const OcpData<D>& d, const OcpWorkspace<D>& w, real_t lam,
                                real_t sv, real_t lo, real_t hi, bool* zero_tried) {
    const real_t slope = d.a.dot(w.w_lambda[0]);
    real_t next = slope < R(0) ? lam - sv / slope : -R(1);
    const bool hi_finite = hi < std::numeric_limits<real_t>::infinity();
    if (!(next > lo) && lo == R(0) && !*zero_tried) {
      next = 0;
      *zero_tried = true;
    } else if (!(next > lo) || (hi_finite && !(next < hi)) || !std::isfinite(next)) {
      next = hi_finite ? R(0.5) * (lo + hi) : R(2) * lo + R(1);
    }
    if (next < R(0)) next = 0;
    return next;
  }
};

}  // namespace auv
