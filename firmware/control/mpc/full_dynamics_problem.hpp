// Scheme (b)'s single-layer OCP, after Wei, Shen & Shi [30] extended to 5-DOF: state
// x = [eta; nu] (10), input tau (5).
//   prediction: x_{k+1} = RK4 of eta' = J(eta) nu, M* nu' = tau + tau_d_hat - C* nu - D* nu
//               (tau and tau_d_hat held over h; tau_d_hat from the linear ESO)
//   stage cost (k = 1..N): |eta_k - eta_ir,k|^2_Q1 + sum_j a_ij |eta_k - eta_j,k - d_ij|^2_Qij
//               + |nu_k - nu_r,k|^2_Q2, with nu_r = J^-1(eta_ir) eta_r' the reference's body
//               velocity (the full-state tracking error of [30]); angles wrapped.
// The same Gauss-Newton SQP (gn_sqp.hpp) solves it: only the sizes differ from the two layers
// of scheme (a).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/position_layer.hpp"
#include "firmware/control/mpc/rk4.hpp"
#include "firmware/control/mpc/velocity_layer.hpp"
#include "firmware/core/config.hpp"
#include "firmware/core/math.hpp"

namespace auv {

using Vec10 = Eigen::Matrix<real_t, 10, 1>;
using Mat10 = Eigen::Matrix<real_t, 10, 10>;
using Mat10x5 = Eigen::Matrix<real_t, 10, 5>;

// [eta'; nu'] and its Jacobians, from the kinematic and dynamic fields of the two layers.
inline bool full_dynamics_field(const Model& m, const Vec5& tau_d, const Vec10& x, const Vec5& tau,
                                Vec10* f, Mat10* fx, Mat10x5* fu) {
  const Vec5 eta = x.head<5>(), nu = x.tail<5>();
  Vec5 eta_dot, nu_dot;
  Mat5 kx, kj, dx, du;
  const bool jac = fx != nullptr;
  if (!kinematics_field(eta, nu, &eta_dot, jac ? &kx : nullptr, jac ? &kj : nullptr)) return false;
  if (!dynamics_field(m, tau_d, nu, tau, &nu_dot, jac ? &dx : nullptr, jac ? &du : nullptr)) {
    return false;
  }
  f->head<5>() = eta_dot;
  f->tail<5>() = nu_dot;
  if (jac) {
    fx->setZero();
    fx->topLeftCorner<5, 5>() = kx;   // d(J nu)/d eta
    fx->topRightCorner<5, 5>() = kj;  // J(eta)
    fx->bottomRightCorner<5, 5>() = dx;
  }
  if (fu != nullptr) {
    fu->setZero();
    fu->bottomRows<5>() = m.mass.cwiseInverse().asDiagonal();
  }
  return true;
}

template <int N>
struct FullDynamicsProblem {
  using Dims = OcpDims<10, 5, N>;

  real_t h = R(0.1);
  Model model{};
  Vec5 tau_d = Vec5::Zero();
  std::array<Vec5, N + 1> eta_ref{};  // eta_ir(t + k h)
  std::array<Vec5, N + 1> nu_ref{};   // J^-1(eta_ir) eta_r'
  Vec5 q1 = Vec5::Zero();
  Vec5 qij = Vec5::Zero();
  Vec5 q2 = Vec5::Zero();
  std::uint8_t neighbour_count = 0;
  std::array<real_t, kMaxNeighbours> weight{};
  std::array<std::array<Vec5, N + 1>, kMaxNeighbours> neighbour_target{};  // eta_j,k + d_ij

  bool step(int, const Vec10& x, const Vec5& u, Vec10* xn, Mat10* A, Mat10x5* B) const {
    const auto f = [this](const Vec10& s, const Vec5& t, Vec10* out, Mat10* fx, Mat10x5* fu) {
      return full_dynamics_field(model, tau_d, s, t, out, fx, fu);
    };
    return rk4_step<10, 5>(f, x, u, h, xn, A, B);
  }

  real_t state_cost(int k, const Vec10& x, Vec10* grad, Vec10* hess) const {
    const std::size_t i = static_cast<std::size_t>(k);
    const Vec5 e = pose_error(x.head<5>(), eta_ref[i]);
    const Vec5 ev = x.tail<5>() - nu_ref[i];
    real_t v = e.dot(q1.cwiseProduct(e)) + ev.dot(q2.cwiseProduct(ev));
    Vec5 g = q1.cwiseProduct(e), hd = q1;
    for (std::uint8_t j = 0; j < neighbour_count; ++j) {
      const Vec5 w = weight[j] * qij;
      const Vec5 ej = pose_error(x.head<5>(), neighbour_target[j][i]);
      v += ej.dot(w.cwiseProduct(ej));
      g += w.cwiseProduct(ej);
      hd += w;
    }
    if (grad != nullptr) {
      grad->head<5>() += R(2) * g;
      grad->tail<5>() += R(2) * q2.cwiseProduct(ev);
    }
    if (hess != nullptr) {
      hess->head<5>() += R(2) * hd;
      hess->tail<5>() += R(2) * q2;
    }
    return v;
  }
};

}  // namespace auv
