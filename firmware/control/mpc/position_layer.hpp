// Position layer of the hierarchical DLMPC, paper (10)-(11): state eta, input nu.
//   prediction: eta_{k+1} = RK4 of eta' = J(eta) nu over h, nu held (docs/solver.md: error)
//   stage cost: |eta_k - eta_ir,k|^2_Q1 + sum_j a_ij |eta_k - eta_j,k - d_ij|^2_Qij (k = 1..N,
//               angles wrapped), where eta_j,k is neighbour j's last broadcast, shifted to our
//               time grid and held at its end.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "firmware/control/mpc/ocp_types.hpp"
#include "firmware/control/mpc/rk4.hpp"
#include "firmware/core/config.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/auv_model.hpp"

namespace auv {

// eta' = J(eta) nu and its Jacobians (columns theta, psi of d/deta; J itself for d/dnu).
inline bool kinematics_field(const Vec5& eta, const Vec5& nu, Vec5* f, Mat5* fx, Mat5* fu) {
  const real_t th = eta[kTheta], ps = eta[kPsi];
  if (!(std::fabs(th) < R(1.5))) return false;
  const real_t ct = std::cos(th), st = std::sin(th), cp = std::cos(ps), sp = std::sin(ps);
  const real_t u = nu[0], v = nu[1], w = nu[2], q = nu[3], r = nu[4];
  (*f)[0] = cp * ct * u - sp * v + cp * st * w;
  (*f)[1] = sp * ct * u + cp * v + sp * st * w;
  (*f)[2] = -st * u + ct * w;
  (*f)[3] = q;
  (*f)[4] = r / ct;
  if (fx != nullptr) {
    fx->setZero();
    (*fx)(0, 3) = -cp * st * u + cp * ct * w;
    (*fx)(1, 3) = -sp * st * u + sp * ct * w;
    (*fx)(2, 3) = -ct * u - st * w;
    (*fx)(4, 3) = r * st / (ct * ct);
    (*fx)(0, 4) = -sp * ct * u - cp * v - sp * st * w;
    (*fx)(1, 4) = cp * ct * u - sp * v + cp * st * w;
  }
  if (fu != nullptr) {
    fu->setZero();
    (*fu)(0, 0) = cp * ct;
    (*fu)(0, 1) = -sp;
    (*fu)(0, 2) = cp * st;
    (*fu)(1, 0) = sp * ct;
    (*fu)(1, 1) = cp;
    (*fu)(1, 2) = sp * st;
    (*fu)(2, 0) = -st;
    (*fu)(2, 2) = ct;
    (*fu)(3, 3) = R(1);
    (*fu)(4, 4) = R(1) / ct;
  }
  return true;
}

template <int N>
struct PositionLayerProblem {
  using Dims = OcpDims<5, 5, N>;

  real_t h = R(0.1);
  std::array<Vec5, N + 1> eta_ref{};  // eta_ir(t + k h)
  Vec5 q1 = Vec5::Zero();
  Vec5 qij = Vec5::Zero();
  std::uint8_t neighbour_count = 0;
  std::array<real_t, kMaxNeighbours> weight{};                             // a_ij
  std::array<std::array<Vec5, N + 1>, kMaxNeighbours> neighbour_target{};  // eta_j,k + d_ij

  bool step(int, const Vec5& x, const Vec5& u, Vec5* xn, Mat5* A, Mat5* B) const {
    const auto f = [](const Vec5& e, const Vec5& n, Vec5* out, Mat5* fx, Mat5* fu) {
      return kinematics_field(e, n, out, fx, fu);
    };
    return rk4_step<5, 5>(f, x, u, h, xn, A, B);
  }

  real_t state_cost(int k, const Vec5& x, Vec5* grad, Vec5* hess) const {
    const Vec5 e = pose_error(x, eta_ref[static_cast<std::size_t>(k)]);
    real_t v = e.dot(q1.cwiseProduct(e));
    if (grad != nullptr) *grad += R(2) * q1.cwiseProduct(e);
    if (hess != nullptr) *hess += R(2) * q1;
    for (std::uint8_t j = 0; j < neighbour_count; ++j) {
      const Vec5 w = weight[j] * qij;
      const Vec5 ej = pose_error(x, neighbour_target[j][static_cast<std::size_t>(k)]);
      v += ej.dot(w.cwiseProduct(ej));
      if (grad != nullptr) *grad += R(2) * w.cwiseProduct(ej);
      if (hess != nullptr) *hess += R(2) * w;
    }
    return v;
  }
};

}  // namespace auv
