// The Gauss-Newton QP in the input steps du for a fixed halfspace multiplier lambda, with the
// input box dlo <= du <= dhi, by projected Newton (Bertsekas 1982): the Newton direction on the
// current face (active inputs held) is one masked Riccati sweep (masked_riccati.hpp); a
// projected arc search handles face changes; it stops exactly when a full Newton step keeps
// the input face and the state face (state_box_lagrangian.hpp). The QP's objective is
//   sum_k |du_k|^2_(R + damping/2) + rg_k^T du_k + lambda a^T du_0
//   + sum_k 1/2 dx_k^T diag(qd_t) dx_k + qg_t^T dx_k + state-box terms at xbar_k + dx_k,
// all data in the workspace (linearisation, bounds, face).
#pragma once

#include <array>

#include "firmware/control/mpc/box_halfspace_projection.hpp"
#include "firmware/control/mpc/masked_riccati.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/solver_settings.hpp"
#include "firmware/control/mpc/stage_matvec.hpp"
#include "firmware/control/mpc/state_box_lagrangian.hpp"
#include "firmware/control/mpc/unit_columns.hpp"

namespace auv {

template <class D>
class ProjectedNewtonBoxQp {
 public:
  AUV_OCP_DIM_NAMES(D);
  using Riccati = MaskedRiccati<D>;
  using StateBox = StateBoxLagrangian<D>;

  // Solves from w->du. Returns true when w->du is the exact box-QP minimiser (a full Newton
  // step that kept its face), false at the cap (*left factorisations) or on failure (*failed).
  // on_face_newton: w->du is already the Newton point of the current face for this lambda
  // (the halfspace's affine update), so an unchanged face needs no new factorisation.
  static bool solve(const OcpData<D>& d, const SolverSettings& s, real_t lambda, int* left,
                    OcpWorkspace<D>* w, bool* failed, bool on_face_newton = false) {
    bool full_prev = on_face_newton;
    std::array<std::array<bool, NU>, N> fixed_prev = w->fixed;
    for (int guard = 0; guard <= s.max_qp_iterations; ++guard) {
      gradient(d, *w, lambda, w->du, &w->grad, &w->dx);
      // The state-box piece at the current point (the Newton step below minimises it).
      const bool state_face_changed = StateBox::set_face(w->dx, w);
      bool same = true;
      bool on_bounds = true;
      select_active_set(fixed_prev, w, &same, &on_bounds);
      if (full_prev && same && on_bounds && !state_face_changed) return true;
      if (*left <= 0) return false;
      --*left;
      if (!Riccati::factor(d, lambda, w) || !hold_blocked_inputs(d, lambda, left, w)) {
        *failed = true;
        return false;
      }
      fixed_prev = w->fixed;
      if (newton_point_inside(*w)) {
        w->du = w->du_newton;
        full_prev = true;
        continue;
      }
      full_prev = false;
      if (!arc_search(d, s, lambda, w)) return false;
      w->du = w->du_trial;
    }
    return false;
  }

  // Gradient of the QP objective at du (plus lambda a on u_0), by one adjoint sweep; the
  // linearised states of du in *dx.
  static void gradient(const OcpData<D>& d, const OcpWorkspace<D>& w, real_t lambda,
                       const UTraj& du, UTraj* g, XTraj* dx) {
    (*dx)[0].setZero();
    for (int k = 0; k < N; ++k) {
      (*dx)[k + 1] = a_times<NX>(w.A[k], w.a_unit[k], (*dx)[k]);
#if defined(AUV_REAL_FLOAT)
      add_mat_vec<NX, NU>(w.B[k], du[k], &(*dx)[k + 1]);
#else
      (*dx)[k + 1].noalias() += w.B[k] * du[k];
#endif
    }
    X costate =
        w.qd_t[N].cwiseProduct((*dx)[N]) + w.qg_t[N] + StateBox::model_derivative(w, N, (*dx)[N]);
    for (int k = N - 1; k >= 0; --k) {
      (*g)[k] = (R(2) * d.r + U::Constant(w.damping)).cwiseProduct(du[k]) + w.rg[k];
#if defined(AUV_REAL_FLOAT)
      add_mat_t_vec<NU, NX>(w.B[k], costate, &(*g)[k]);
#else
      (*g)[k].noalias() += w.B[k].transpose() * costate;
#endif
      if (k == 0) {
        (*g)[k] += lambda * d.a;
      } else {
        X prev = w.qd_t[k].cwiseProduct((*dx)[k]) + w.qg_t[k] +
                 StateBox::model_derivative(w, k, (*dx)[k]);
        add_at_times<NX, 1>(w.A[k], w.a_unit[k], costate, &prev);
        costate = prev;
      }
    }
  }

  // Value of the QP objective at du (without constants).
  static real_t value(const OcpData<D>& d, const OcpWorkspace<D>& w, real_t lambda,
                      const UTraj& du) {
    X dx = X::Zero();
    real_t v = lambda * d.a.dot(du[0]);
    for (int k = 0; k < N; ++k) {
      v += du[k].dot((d.r + U::Constant(R(0.5) * w.damping)).cwiseProduct(du[k])) +
           w.rg[k].dot(du[k]);
      X next = a_times<NX>(w.A[k], w.a_unit[k], dx);
#if defined(AUV_REAL_FLOAT)
      add_mat_vec<NX, NU>(w.B[k], du[k], &next);
#else
      next.noalias() += w.B[k] * du[k];
#endif
      dx = next;
      v += R(0.5) * dx.dot(w.qd_t[k + 1].cwiseProduct(dx)) + w.qg_t[k + 1].dot(dx);
      v += StateBox::model_value(w, k + 1, dx);
    }
    return v;
  }

 private:
  // Bertsekas' epsilon-active set: inputs within eps of a bound that the gradient pushes
  // against are held on that bound; eps shrinks with the projected-gradient norm, so at the
  // solution only the truly active bounds are held. *same: the held set is fixed_prev;
  // *on_bounds: every held input already sits on its bound.
  static void select_active_set(const std::array<std::array<bool, NU>, N>& fixed_prev,
                                OcpWorkspace<D>* w, bool* same, bool* on_bounds) {
    real_t pg = 0;
    for (int k = 0; k < N; ++k) {
      const U z = clip_box<NU>(U(w->du[k] - w->grad[k]), w->dlo[k], w->dhi[k]);
      pg = std::fmax(pg, (z - w->du[k]).cwiseAbs().maxCoeff());
    }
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
        if (f && x != w->fix_value[k][i]) *on_bounds = false;
        if (f != fixed_prev[k][i]) *same = false;
      }
    }
  }

  // A free input sitting on its bound whose Newton step points out of the box would be
  // clipped on the arc, which can destroy descent: hold it too and recompute the step (each
  // pass holds at least one more input, so N * NU passes suffice). False on a failed sweep.
  static bool hold_blocked_inputs(const OcpData<D>& d, real_t lambda, int* left,
                                  OcpWorkspace<D>* w) {
    constexpr int kMaxRounds = N * NU;
    for (int pass = 0; pass < kMaxRounds; ++pass) {
      if (*left <= 0) break;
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
      if (!Riccati::factor(d, lambda, w)) return false;
    }
    return true;
  }

  static bool newton_point_inside(const OcpWorkspace<D>& w) {
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < NU; ++i) {
        const real_t v = w.du_newton[k][i];
        if (v < w.dlo[k][i] || v > w.dhi[k][i]) return false;
      }
    }
    return true;
  }

  // Backtracking along the projected arc du -> clip(du + alpha (du_newton - du)) with an Armijo
  // test on the QP value; the accepted point in w->du_trial. False if no decrease was found.
  static bool arc_search(const OcpData<D>& d, const SolverSettings& s, real_t lambda,
                         OcpWorkspace<D>* w) {
    const real_t q0 = value(d, *w, lambda, w->du);
    real_t alpha = 1;
    for (int ls = 0; ls <= s.max_line_search; ++ls) {
      real_t decrease = 0;
      for (int k = 0; k < N; ++k) {
        const U z = w->du[k] + alpha * (w->du_newton[k] - w->du[k]);
        w->du_trial[k] = clip_box<NU>(z, w->dlo[k], w->dhi[k]);
        decrease += w->grad[k].dot(w->du_trial[k] - w->du[k]);
      }
      const real_t q = value(d, *w, lambda, w->du_trial);
      if (q <= q0 + R(1e-4) * decrease) return true;
      alpha *= R(0.5);
    }
    return false;
  }
};

}  // namespace auv
