// Masked Riccati recursion for the QP on one face (gn_sqp.hpp, box_qp.hpp): the minimiser of
//   sum_k |du_k|^2_(R + damping/2) + rg_k^T du_k + 1/2 dx_k^T diag(qd_k) dx_k + qg_k^T dx_k
//   + lambda a^T du_0,   dx_{k+1} = A_k dx_k + B_k du_k, dx_0 = 0,
// with the inputs w->fixed held at w->fix_value (the face). Held inputs are masked out of each
// stage's input Hessian (unit row and column, the held value on the right-hand side), so one
// backward sweep of small Cholesky solves gives the face's feedback K, feed-forward kff, and at
// stage 0 the slope of u_0 in lambda (w->w_lambda[0]; lambda_path extends it to all stages).
//
// Factor reuse: a stage's factors depend only on the data of that stage and the stages after
// it. Between factorisations of one QP the sweep therefore restarts at the highest stage whose
// input face (here) or state face (w->face_top, set by the state box) changed; the stages above
// keep their value functions P_fact, p_fact, bit for bit.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/control/mpc/ocp_bounds.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/small_cholesky.hpp"
#include "firmware/control/mpc/small_products.hpp"
#include "firmware/control/mpc/stage_matvec.hpp"
#include "firmware/control/mpc/state_box_lagrangian.hpp"
#include "firmware/control/mpc/unit_columns.hpp"

namespace auv {

template <class D>
class MaskedRiccati {
 public:
  AUV_OCP_DIM_NAMES(D);
  using StateBox = StateBoxLagrangian<D>;
  // Value update on stages with held inputs: the general form in float, the collapsed one in
  // double (see value_update).
  static constexpr bool kJosephOnHeldStages = sizeof(real_t) < sizeof(double);

  // Minimiser of the QP on the face where w->fixed components are held at w->fix_value; result
  // in w->du_newton, the lambda slope of u_0 in w->w_lambda[0]. False on a non-positive pivot
  // or a non-finite step.
  static bool factor(const OcpData<D>& d, real_t lambda, OcpWorkspace<D>* w) {
    const int top = first_stale_stage(*w);
    w->face_top = -1;
    w->fact_valid = false;  // until this sweep has finished
    MXX P;                  // value-function Hessian P_{k+1}
    X p;                    // value-function gradient p_{k+1}
    if (top == N - 1) {
      X qd;
      StateBox::face_model(*w, N, &qd, &p);
      P = qd.asDiagonal();
    } else {
      P = w->P_fact[top];  // P_{top+1}
      p = w->p_fact[top];
    }
    const U hu = R(2) * d.r + U::Constant(w->damping);
    for (int k = top; k >= 0; --k) {
      StageHessian st;
      if (!factor_stage(d, lambda, k, P, p, hu, w, &st)) return false;
      if (k == 0) break;
      value_update(k, st, *w, &P, &p);
      w->P_fact[k - 1] = P;
      w->p_fact[k - 1] = p;
    }
    if (!forward_pass(w)) return false;
    w->fact_valid = true;
    return true;
  }

  // The lambda slope of the whole face solution, w_lambda[1..N-1], propagated forward from
  // w_lambda[0] with the last factorisation's gains (only needed when the face was solved
  // exactly, so factor leaves it to the caller).
  static void lambda_path(OcpWorkspace<D>* w) {
    X ds = X::Zero();
    for (int k = 0; k < N; ++k) {
#if defined(AUV_REAL_FLOAT)
      if (k > 0) set_mat_vec<NU, NX>(w->K[k], ds, &w->w_lambda[k]);
#else
      if (k > 0) w->w_lambda[k].noalias() = w->K[k] * ds;
#endif
      X ns = a_times<NX>(w->A[k], w->a_unit[k], ds);
#if defined(AUV_REAL_FLOAT)
      add_mat_vec<NX, NU>(w->B[k], w->w_lambda[k], &ns);
#else
      ns.noalias() += w->B[k] * w->w_lambda[k];
#endif
      ds = ns;
    }
  }

 private:
  // The stage's quadratic model in (dx_k, du_k) with the value function of stage k + 1.
  struct StageHessian {
    MUU huu;  // input Hessian (unmasked)
    MUX hux;  // input-state cross term
    U h;      // input gradient (with lambda a at k = 0)
  };

  // Highest stage to refactorise: N - 1 after a new linearisation, else the highest stage whose
  // input face or state face changed since the last factorisation (stage 0 always: lambda
  // enters there).
  static int first_stale_stage(const OcpWorkspace<D>& w) {
    int top = N - 1;
    if (w.fact_valid) {
      top = w.face_top < N - 1 ? w.face_top : N - 1;
      for (int k = N - 1; k > top && k > 0; --k) {
        if (input_face_changed(w, k)) top = k;
      }
      if (top < 0) top = 0;
    }
    return top;
  }

  // Feedback K_k and feed-forward kff_k of stage k on its face (and at k = 0 the lambda slope),
  // from the value function P, p of stage k + 1.
  static bool factor_stage(const OcpData<D>& d, real_t lambda, int k, const MXX& P, const X& p,
                           const U& hu, OcpWorkspace<D>* w, StageHessian* st) {
    for (int i = 0; i < NU; ++i) w->face_fact[k][i] = input_face_of(*w, k, i);
    const MXX& A = w->A[k];
    const typename D::MXU& B = w->B[k];
    MUX btp;
    tmul<NU, NX, NX>(B, P, &btp);
    MUU& huu = st->huu;
    huu = hu.asDiagonal();
    mul_add<NU, NX, NU>(btp, B, &huu);
    times_a<NU, NX>(btp, A, w->a_unit[k], &st->hux);
    U& h = st->h;
    h = w->rg[k];
#if defined(AUV_REAL_FLOAT)
    add_mat_t_vec<NU, NX>(B, p, &h);
#else
    h.noalias() += B.transpose() * p;
#endif
    if (k == 0) h += lambda * d.a;

    MUU hm = huu;
    U rhs = -h;
    MUX rhs_x = -st->hux;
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
      cholesky_solve<NU, NX + 2>(hm, inv_diag, &sol_rhs);
    } else {
      cholesky_solve<NU, NX + 2, NX + 1>(hm, inv_diag, &sol_rhs);
    }
    w->K[k] = sol_rhs.template leftCols<NX>();
    w->kff[k] = sol_rhs.col(NX);
    if (k == 0) w->w_lambda[0] = sol_rhs.col(NX + 1);
    return true;
  }

  // Value function of stage k under the policy u = K x + kff: Q + A'PA + K'huu K + K'hux + hux'K
  // and q + A'p + hux'kff + K'(h + huu kff). On a stage with no held input K and kff are the
  // unconstrained minimisers (huu K = -hux, huu kff = -h) and this collapses to Q + A'PA + hux'K,
  // q + A'p + hux'kff (two products fewer). With held inputs the same identities hold on the
  // free rows (the held rows of K are zero), so the collapsed form is exact there too, but it is
  // first-order sensitive to rounding in K (P is a difference of nearly equal terms when R is
  // small): in float it left a stationarity residual of 1.15x the KKT test's tolerance, so float
  // keeps the general (Joseph-like, second-order) form on such stages; double uses the collapsed
  // one (three 5x5 products fewer, -15 % on the worst instance; docs/solver.md).
  static void value_update(int k, const StageHessian& st, const OcpWorkspace<D>& w, MXX* P, X* p) {
    const MXX& A = w.A[k];
    const MUX& K = w.K[k];
    const U& kf = w.kff[k];
    const std::uint16_t unit = w.a_unit[k];
    MXX pa;
    times_a<NX, NX>(*P, A, unit, &pa);
    X qd, pv;
    StateBox::face_model(w, k, &qd, &pv);
    MXX pn = qd.asDiagonal();
    add_at_times<NX, NX>(A, unit, pa, &pn);
    add_at_times<NX, 1>(A, unit, *p, &pv);
#if defined(AUV_REAL_FLOAT)
    add_mat_t_vec<NX, NU>(st.hux, kf, &pv);
#else
    pv.noalias() += st.hux.transpose() * kf;
#endif
    bool any_fixed = false;
    for (int i = 0; i < NU; ++i) any_fixed = any_fixed || w.fixed[k][i];
#if defined(AUV_REAL_FLOAT)
    if (kJosephOnHeldStages && any_fixed) {
      // K'huu K + K'hux + hux'K as K'(huu K + 2 hux): the same after the symmetrisation below,
      // one product fewer, and still second-order in a rounding error of K (huu K + hux = 0 on
      // the free rows).
      MUX hk;
      mul<NU, NU, NX>(st.huu, K, &hk);
      hk += R(2) * st.hux;
      small_product<true, true, NX, NU, NX>(K, hk, &pn);
      U t = st.h;
      small_product<false, true, NU, NU, 1>(st.huu, kf, &t);
      small_product<true, true, NX, NU, 1>(K, t, &pv);
    } else {
#else
    (void)any_fixed;
    {
#endif
      small_product<true, true, NX, NU, NX>(st.hux, K, &pn);
    }
    *P = R(0.5) * (pn + pn.transpose());
    *p = pv;
  }

  // du_newton from the gains, forward from dx_0 = 0; false if any step is not finite.
  static bool forward_pass(OcpWorkspace<D>* w) {
    X dx = X::Zero();
    for (int k = 0; k < N; ++k) {
      w->du_newton[k] = w->kff[k];
#if defined(AUV_REAL_FLOAT)
      add_mat_vec<NU, NX>(w->K[k], dx, &w->du_newton[k]);
#else
      w->du_newton[k].noalias() += w->K[k] * dx;
#endif
      X nx = a_times<NX>(w->A[k], w->a_unit[k], dx);
#if defined(AUV_REAL_FLOAT)
      add_mat_vec<NX, NU>(w->B[k], w->du_newton[k], &nx);
#else
      nx.noalias() += w->B[k] * w->du_newton[k];
#endif
      dx = nx;
    }
    for (int k = 0; k < N; ++k) {
      if (!all_finite_vec<NU>(w->du_newton[k])) return false;
    }
    return true;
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
};

}  // namespace auv
