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

// sin and cos of base + delta from those of base: a degree-8 Taylor series of delta when
// |delta| <= 0.05 (truncation below 1e-17, i.e. at double rounding), libm otherwise. The RK4
// stages of one step move theta and psi by at most h/2 |q|, h |r / cos theta| ~ 0.03 rad, so
// three of the four stage evaluations need no libm call.
inline void sincos_near(real_t base, real_t s0, real_t c0, real_t delta, real_t* s, real_t* c) {
  if (!(std::fabs(delta) <= R(0.05))) {
    *s = std::sin(base + delta);
    *c = std::cos(base + delta);
    return;
  }
  const real_t d2 = delta * delta;
  const real_t sd = delta * (R(1) - d2 / R(6) * (R(1) - d2 / R(20) * (R(1) - d2 / R(42))));
  const real_t cd =
      R(1) - d2 / R(2) * (R(1) - d2 / R(12) * (R(1) - d2 / R(30) * (R(1) - d2 / R(56))));
  *s = s0 * cd + c0 * sd;
  *c = c0 * cd - s0 * sd;
}

// The entries kinematics_field can set non-zero: d/deta has the columns theta and psi only (rows
// x, y: both, z and psi: theta, theta: none); d/dnu is J(eta).
using KinematicsSparsity = FieldSparsity<Sparsity<5, 0x18, 0x18, 0x08, 0x00, 0x08>,
                                         Sparsity<5, 0x07, 0x07, 0x05, 0x08, 0x10>>;

// eta' = J(eta) nu and its Jacobians (columns theta, psi of d/deta; J itself for d/dnu), with
// the trigonometric values of theta and psi given.
inline bool kinematics_field(real_t th, real_t ct, real_t st, real_t cp, real_t sp, const Vec5& nu,
                             Vec5* f, Mat5* fx, Mat5* fu) {
  if (!(std::fabs(th) < R(1.5))) return false;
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

inline bool kinematics_field(const Vec5& eta, const Vec5& nu, Vec5* f, Mat5* fx, Mat5* fu) {
  const real_t th = eta[kTheta], ps = eta[kPsi];
  return kinematics_field(th, std::cos(th), std::sin(th), std::cos(ps), std::sin(ps), nu, f, fx,
                          fu);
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
    // One libm sincos per angle and step; the stages' angles are near x's (sincos_near).
    const real_t th0 = x[kTheta], ps0 = x[kPsi];
    const real_t st0 = std::sin(th0), ct0 = std::cos(th0), sp0 = std::sin(ps0), cp0 = std::cos(ps0);
    const auto f = [&](const Vec5& e, const Vec5& n, Vec5* out, Mat5* fx, Mat5* fu) {
      real_t st, ct, sp, cp;
      sincos_near(th0, st0, ct0, e[kTheta] - th0, &st, &ct);
      sincos_near(ps0, sp0, cp0, e[kPsi] - ps0, &sp, &cp);
      return kinematics_field(e[kTheta], ct, st, cp, sp, n, out, fx, fu);
    };
    return rk4_step<5, 5, KinematicsSparsity>(f, x, u, h, xn, A, B);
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
