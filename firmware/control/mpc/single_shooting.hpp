// Single shooting for the Gauss-Newton SQP (gn_sqp.hpp): the rollout of an input trajectory
// through the problem's prediction model (states, Jacobians, NLP cost and merit) and the
// Gauss-Newton model of the cost at the rolled-out point, which the QP (halfspace_qp.hpp,
// box_qp.hpp) minimises. The problem concept is described in gn_sqp.hpp.
#pragma once

#include <array>
#include <cmath>

#include "firmware/control/mpc/ocp_bounds.hpp"
#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/solver_settings.hpp"
#include "firmware/control/mpc/state_box_lagrangian.hpp"
#include "firmware/control/mpc/unit_columns.hpp"

namespace auv {

template <class Problem>
class SingleShooting {
 public:
  using D = typename Problem::Dims;
  AUV_OCP_DIM_NAMES(D);

  // Rollout of u from x0: states, Jacobians (if A, B non-null), the NLP cost J and the merit
  // J + augmented-Lagrangian box terms at multipliers y.
  static bool rollout(const Problem& problem, const OcpData<D>& d, const SolverSettings& s,
                      const StateMultipliers<D>& y, const UTraj& u, XTraj* x, std::array<MXX, N>* A,
                      std::array<MXU, N>* B, real_t* cost, real_t* merit) {
    (*x)[0] = d.x0;
    real_t c = 0, box = 0;
    for (int k = 0; k < N; ++k) {
      if (!problem.step(k, (*x)[k], u[k], &(*x)[k + 1], A ? &(*A)[k] : nullptr,
                        B ? &(*B)[k] : nullptr)) {
        return false;
      }
      const U du = u[k] - d.u_ref[k];
      c += du.dot(d.r.cwiseProduct(du));
      c += problem.state_cost(k + 1, (*x)[k + 1], nullptr, nullptr);
      box += StateBoxLagrangian<D>::stage_value(d, s, k + 1, y.hi[k], y.lo[k], (*x)[k + 1], nullptr,
                                                nullptr);
    }
    *cost = c;
    *merit = c + box;
    return std::isfinite(*merit) && all_finite_vec<NX>((*x)[N]);
  }

  // Gauss-Newton model of the cost at (u, x) with the Jacobians w->A, w->B of its rollout (and
  // the unit columns of A); the state-box terms use the multipliers and the linearisation
  // point the workspace points to (w->y, w->xbar).
  static void linearise_cost(const Problem& problem, const OcpData<D>& d, const UTraj& u,
                             const XTraj& x, OcpWorkspace<D>* w) {
    for (int k = 0; k < N; ++k) {
      w->rg[k] = R(2) * d.r.cwiseProduct(u[k] - d.u_ref[k]);
      w->a_unit[k] = unit_columns<NX>(w->A[k]);
    }
    for (int k = 0; k <= N; ++k) {
      w->qg_t[k].setZero();
      w->qd_t[k].setZero();
      if (k > 0) problem.state_cost(k, x[k], &w->qg_t[k], &w->qd_t[k]);
      w->dx[k].setZero();
    }
    StateBoxLagrangian<D>::set_offsets(d, w);
    StateBoxLagrangian<D>::set_face(w->dx, w);
  }
};

}  // namespace auv
