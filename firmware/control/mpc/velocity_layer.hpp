// Velocity layer of the hierarchical DLMPC, paper (17)-(18): state nu, input tau.
//   prediction: nu_{k+1} = RK4 of M* nu' = tau + tau_d_hat - C*(nu) nu - D*(nu) nu over h,
//               tau and tau_d_hat held (the observer's estimate, zero without one)
//   stage cost: |nu_k - nu_d,k|^2_Q2 (k = 1..N), nu_d = the position layer's optimal velocity
//               sequence (nu_d,k = its k-th input, the last one held).
#pragma once

#include <array>
#include <cmath>

#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/rk4.hpp"
#include "firmware/core/config.hpp"
#include "firmware/model/auv_model.hpp"

namespace auv {

// nu' = M^-1 (tau + tau_d - C(nu) nu - D(nu) nu) and its Jacobians.
inline bool dynamics_field(const Model& m, const Vec5& tau_d, const Vec5& nu, const Vec5& tau,
                           Vec5* f, Mat5* fx, Mat5* fu) {
  *f = (tau + tau_d - m.coriolis(nu) - m.damping(nu)).cwiseQuotient(m.mass);
  if (fx != nullptr) {
    // fx = -M^-1 d(C(nu) nu + D(nu) nu)/dnu, entry by entry on DynamicsSparsity (the others are
    // -0 / m_ii = -0).
    const real_t u = nu[0], v = nu[1], w = nu[2], q = nu[3], r = nu[4];
    const real_t m11 = m.mass[0], m22 = m.mass[1], m33 = m.mass[2];
    const auto set = [&](int i, int j, real_t jc) { (*fx)(i, j) = -jc / m.mass[i]; };
    fx->setConstant(-R(0));
    for (int i = 0; i < 5; ++i) set(i, i, m.d_lin[i] + R(2) * m.d_quad[i] * std::fabs(nu[i]));
    set(0, 1, -m22 * r);
    set(0, 2, m33 * q);
    set(0, 3, m33 * w);
    set(0, 4, -m22 * v);
    set(1, 0, m11 * r);
    set(1, 4, m11 * u);
    set(2, 0, -m11 * q);
    set(2, 3, -m11 * u);
    set(3, 0, (m11 - m33) * w);
    set(3, 2, (m11 - m33) * u);
    set(4, 0, (m22 - m11) * v);
    set(4, 1, (m22 - m11) * u);
  }
  if (fu != nullptr) *fu = m.mass.cwiseInverse().asDiagonal();
  return true;
}

// The entries dynamics_field can set non-zero: d/dnu has those of d(C(nu) nu)/dnu plus the
// diagonal (surge row dense; sway and yaw rows u, v, r; heave and pitch rows u, w, q); d/dtau is
// the diagonal M^-1.
using DynamicsSparsity = FieldSparsity<Sparsity<5, 0x1F, 0x13, 0x0D, 0x0D, 0x13>,
                                       Sparsity<5, 0x01, 0x02, 0x04, 0x08, 0x10>>;

template <int N>
struct VelocityLayerProblem {
  using Dims = OcpDims<5, 5, N>;

  real_t h = R(0.1);
  Model model{};
  Vec5 tau_d = Vec5::Zero();
  std::array<Vec5, N + 1> nu_ref{};
  Vec5 q2 = Vec5::Zero();

  bool step(int, const Vec5& x, const Vec5& u, Vec5* xn, Mat5* A, Mat5* B) const {
    const auto f = [this](const Vec5& n, const Vec5& t, Vec5* out, Mat5* fx, Mat5* fu) {
      return dynamics_field(model, tau_d, n, t, out, fx, fu);
    };
    return rk4_step<5, 5, DynamicsSparsity>(f, x, u, h, xn, A, B);
  }

  real_t state_cost(int k, const Vec5& x, Vec5* grad, Vec5* hess) const {
    const Vec5 e = x - nu_ref[static_cast<std::size_t>(k)];
    if (grad != nullptr) *grad += R(2) * q2.cwiseProduct(e);
    if (hess != nullptr) *hess += R(2) * q2;
    return e.dot(q2.cwiseProduct(e));
  }
};

}  // namespace auv
