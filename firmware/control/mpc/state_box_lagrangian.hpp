// The state box x_lo <= x_k <= x_hi (k = 1..N) of the OCP as an augmented Lagrangian (PHR form,
// penalty rho = 2 state_penalty), for the Gauss-Newton SQP (gn_sqp.hpp):
//   sum_i [max(0, y_i + rho g_i)^2 - y_i^2] / (2 rho)  for g = x - x_hi and g = x_lo - x.
// With y = 0 it is the quadratic penalty state_penalty * violation^2; at the optimal
// multipliers its minimiser is the hard-constrained one (exact), and a multiplier held at its
// cap y_max makes it an exact L1 penalty of weight y_max plus the quadratic, which is what an
// unreachable box (e.g. x_0 outside it) gets.
//
// Two views of the same term:
//   * on a state trajectory (the NLP merit, the multiplier update, the residuals);
//   * inside the QP, on the linearised states xbar + dx (the workspace's xbar, y, rho): a
//     piecewise quadratic whose piece is the "state face" (which components have
//     y + rho g > 0); set_face chooses the piece and its quadratic model.
#pragma once

#include <cmath>
#include <limits>

#include "firmware/control/mpc/ocp_bounds.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/solver_settings.hpp"

namespace auv {

template <class D>
class StateBoxLagrangian {
 public:
  AUV_OCP_DIM_NAMES(D);
  using Multipliers = StateMultipliers<D>;

  static bool settings_valid(const SolverSettings& s) {
    return s.state_penalty > R(0) && s.state_multiplier_max >= R(0) && s.state_tol > R(0);
  }

  // Warm start of the multipliers: kept when usable (finite), else zero; always projected
  // onto [0, state_multiplier_max].
  static void clamp_warm_start(const SolverSettings& s, bool usable, Multipliers* y) {
    for (int k = 0; k < N; ++k) {
      if (!usable || !all_finite_vec<NX>(y->hi[k]) || !all_finite_vec<NX>(y->lo[k])) {
        y->hi[k].setZero();
        y->lo[k].setZero();
      }
      y->hi[k] = y->hi[k].cwiseMax(R(0)).cwiseMin(s.state_multiplier_max);
      y->lo[k] = y->lo[k].cwiseMax(R(0)).cwiseMin(s.state_multiplier_max);
    }
  }

  // The term of one stage k at multipliers yh, yl; its gradient and Gauss-Newton Hessian
  // diagonal are added in place (both nullable).
  static real_t stage_value(const OcpData<D>& d, const SolverSettings& s, int k, const X& yh,
                            const X& yl, const X& x, X* grad, X* hess) {
    const real_t rho = R(2) * s.state_penalty;
    const real_t inv2rho = R(1) / (R(2) * rho);
    real_t v = 0;
    for (int i = 0; i < NX; ++i) {
      if (bounded_above(state_hi(d, k)[i])) {
        const real_t t = yh[i] + rho * (x[i] - state_hi(d, k)[i]);
        if (t > R(0)) {
          v += (t * t - yh[i] * yh[i]) * inv2rho;
          if (grad != nullptr) (*grad)[i] += t;
          if (hess != nullptr) (*hess)[i] += rho;
        } else {
          v -= yh[i] * yh[i] * inv2rho;
        }
      }
      if (bounded_below(state_lo(d, k)[i])) {
        const real_t t = yl[i] + rho * (state_lo(d, k)[i] - x[i]);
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

  // The term over x_1..x_N.
  static real_t value(const OcpData<D>& d, const SolverSettings& s, const Multipliers& y,
                      const XTraj& x) {
    real_t v = 0;
    for (int k = 1; k <= N; ++k) {
      v += stage_value(d, s, k, y.hi[k - 1], y.lo[k - 1], x[k], nullptr, nullptr);
    }
    return v;
  }

  // First-order update y <- P(y + rho g); returns the primal-dual residual before the update.
  static real_t update_multipliers(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                                   Multipliers* y) {
    return multipliers_pass<true>(d, s, x, y);
  }

  // The primal-dual residual max |P(y + rho g) - y| / rho / (1 + |bound|) (see state_tol).
  static real_t residual(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                         const Multipliers& y) {
    Multipliers copy = y;
    return multipliers_pass<false>(d, s, x, &copy);
  }

  // A violated box component whose multiplier sits at the cap: the box cannot be met.
  static bool capped(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                     const Multipliers& y) {
    const real_t tol = s.state_tol;
    for (int k = 1; k <= N; ++k) {
      for (int i = 0; i < NX; ++i) {
        const real_t scale_hi = R(1) + std::fabs(state_hi(d, k)[i]);
        const real_t scale_lo = R(1) + std::fabs(state_lo(d, k)[i]);
        if (y.hi[k - 1][i] >= s.state_multiplier_max &&
            x[k][i] - state_hi(d, k)[i] > tol * scale_hi) {
          return true;
        }
        if (y.lo[k - 1][i] >= s.state_multiplier_max &&
            state_lo(d, k)[i] - x[k][i] > tol * scale_lo) {
          return true;
        }
      }
    }
    return false;
  }

  // Largest state-box violation of x_1..x_N (0 when all are inside).
  static real_t violation(const OcpData<D>& d, const XTraj& x) {
    real_t v = 0;
    for (int k = 1; k <= N; ++k) {
      v = std::fmax(v, (x[k] - state_hi(d, k)).cwiseMax(state_lo(d, k) - x[k]).maxCoeff());
    }
    return v;
  }

  // QP view. The QP models each term exactly: on xbar + dx it is the piecewise quadratic
  // max(0, y + rho g)^2 / (2 rho). This sets the state face at dx (which terms are on; their
  // quadratic model is face_model), raises w->face_top to the highest stage whose face changed
  // (the Riccati sweep restarts there), and says whether the face changed. Semi-smooth Newton:
  // the QP iterates until a full Newton step keeps both the input face and the state face.
  // Reads the offsets of set_offsets.
  static bool set_face(const XTraj& dx, OcpWorkspace<D>* w) {
    const real_t rho = w->rho;
    bool changed = false;
    for (int k = 1; k <= N; ++k) {
      const X& th = w->box_t0_hi[k - 1];
      const X& tl = w->box_t0_lo[k - 1];
      for (int i = 0; i < NX; ++i) {
        // An unbounded side has offset -inf, so it is never on.
        const bool hi_on = th[i] + rho * dx[k][i] > R(0);
        const bool lo_on = tl[i] - rho * dx[k][i] > R(0);
        if (hi_on != w->box_hi_on[k][i] || lo_on != w->box_lo_on[k][i]) {
          changed = true;
          if (k > w->face_top) w->face_top = k;
        }
        w->box_hi_on[k][i] = hi_on;
        w->box_lo_on[k][i] = lo_on;
      }
    }
    return changed;
  }

  // The quadratic model of stage k (1..N) on the current state face: the tracking cost qd_t,
  // qg_t plus the terms that are on (Hessian rho, gradient the offset), for the Riccati sweep.
  static void face_model(const OcpWorkspace<D>& w, int k, X* qd, X* qg) {
    *qd = w.qd_t[k];
    *qg = w.qg_t[k];
    const X& th = w.box_t0_hi[k - 1];
    const X& tl = w.box_t0_lo[k - 1];
    for (int i = 0; i < NX; ++i) {
      if (w.box_hi_on[k][i]) {
        (*qd)[i] += w.rho;
        (*qg)[i] += th[i];
      }
      if (w.box_lo_on[k][i]) {
        (*qd)[i] += w.rho;
        (*qg)[i] -= tl[i];
      }
    }
  }

  // The offsets y + rho g(xbar) of each term at the linearisation point (-inf on an unbounded
  // side), which set_face reads: xbar, y and rho are fixed for all QP iterations of one
  // linearisation, so each face test is one multiply-add.
  static void set_offsets(const OcpData<D>& d, OcpWorkspace<D>* w) {
    const real_t rho = w->rho;
    const XTraj& xb = *w->xbar;
    const Multipliers& y = *w->y;
    constexpr real_t kInf = std::numeric_limits<real_t>::infinity();
    for (int k = 1; k <= N; ++k) {
      for (int i = 0; i < NX; ++i) {
        const real_t hi = state_hi(d, k)[i];
        const real_t lo = state_lo(d, k)[i];
        w->box_t0_hi[k - 1][i] = bounded_above(hi) ? y.hi[k - 1][i] + rho * (xb[k][i] - hi) : -kInf;
        w->box_t0_lo[k - 1][i] = bounded_below(lo) ? y.lo[k - 1][i] + rho * (lo - xb[k][i]) : -kInf;
      }
    }
  }

  // Derivative of the terms of stage k at xbar_k + dx_k (exact, whatever the face), from the
  // offsets of set_offsets: the same t = y + rho g the face test reads.
  static X model_derivative(const OcpWorkspace<D>& w, int k, const X& dx) {
    const X& th = w.box_t0_hi[k - 1];
    const X& tl = w.box_t0_lo[k - 1];
    X g;
    for (int i = 0; i < NX; ++i) {
      const real_t rdx = w.rho * dx[i];
      const real_t a = th[i] + rdx;
      const real_t b = tl[i] - rdx;
      g[i] = (a > R(0) ? a : R(0)) - (b > R(0) ? b : R(0));
    }
    return g;
  }

  // Value of the terms of stage k at xbar_k + dx_k (without the constant -y^2 / (2 rho)).
  static real_t model_value(const OcpWorkspace<D>& w, int k, const X& dx) {
    const X& th = w.box_t0_hi[k - 1];
    const X& tl = w.box_t0_lo[k - 1];
    real_t v = 0;
    for (int i = 0; i < NX; ++i) {
      const real_t rdx = w.rho * dx[i];
      const real_t a = th[i] + rdx;
      const real_t b = tl[i] - rdx;
      if (a > R(0)) v += a * a;
      if (b > R(0)) v += b * b;
    }
    return v * (R(1) / (R(2) * w.rho));
  }

 private:
  // Residual of one multiplier: |P(y + rho g) - y| / rho, relative to 1 + |bound| (zero iff
  // g <= 0 with y = 0, or g = 0 with y > 0, or y at its cap with g > 0).
  static real_t multiplier_step(const SolverSettings& s, real_t y, real_t g, real_t bound,
                                real_t* y_new) {
    const real_t rho = R(2) * s.state_penalty;
    *y_new = clamp_scalar(y + rho * g, R(0), s.state_multiplier_max);
    return std::fabs(*y_new - y) / rho / (R(1) + std::fabs(bound));
  }

  template <bool kUpdate>
  static real_t multipliers_pass(const OcpData<D>& d, const SolverSettings& s, const XTraj& x,
                                 Multipliers* y) {
    real_t r = 0;
    for (int k = 1; k <= N; ++k) {
      X& yh = y->hi[k - 1];
      X& yl = y->lo[k - 1];
      const X& hi = state_hi(d, k);
      const X& lo = state_lo(d, k);
      for (int i = 0; i < NX; ++i) {
        real_t yn = 0;
        if (bounded_above(hi[i])) {
          r = std::fmax(r, multiplier_step(s, yh[i], x[k][i] - hi[i], hi[i], &yn));
          if (kUpdate) yh[i] = yn;
        }
        if (bounded_below(lo[i])) {
          r = std::fmax(r, multiplier_step(s, yl[i], lo[i] - x[k][i], lo[i], &yn));
          if (kUpdate) yl[i] = yn;
        }
      }
    }
    return r;
  }
};

}  // namespace auv
