// Nominal 5-DOF AUV model, paper equations (1)-(3):
//   eta_dot = J(eta) nu,   M nu_dot + C(nu) nu + D(nu) nu (+ g(eta)) = tau + tau_c.
// eta = [x y z theta psi] (earth frame), nu = [u v w q r] (body frame).
//
// Templated on the scalar so the host simulator's plant (always double) and the controller
// (real_t) share one implementation of the equations.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "firmware/core/config.hpp"

namespace auv {

template <typename S>
struct ModelT {
  using V5 = Eigen::Matrix<S, 5, 1>;
  using M5 = Eigen::Matrix<S, 5, 5>;

  V5 mass;      // diag of M
  V5 d_lin;     // linear damping
  V5 d_quad;    // quadratic damping
  S restoring;  // (z_G W - z_B B), pitch restoring moment coefficient (N m)

  M5 M() const { return mass.asDiagonal(); }
  M5 M_inv() const { return mass.cwiseInverse().asDiagonal(); }

  // Coriolis-centripetal matrix (skew-symmetric, so nu^T C(nu) nu = 0):
  // C(nu) nu = [m33 w q - m22 v r, m11 u r, -m11 u q, (m11 - m33) u w, (m22 - m11) u v].
  M5 C(const V5& nu) const {
    const S u = nu[0], v = nu[1], w = nu[2];
    const S m11 = mass[0], m22 = mass[1], m33 = mass[2];
    M5 c = M5::Zero();
    c(0, 3) = m33 * w;
    c(0, 4) = -m22 * v;
    c(1, 4) = m11 * u;
    c(2, 3) = -m11 * u;
    c(3, 0) = -m33 * w;
    c(3, 2) = m11 * u;
    c(4, 0) = m22 * v;
    c(4, 1) = -m11 * u;
    return c;
  }

  // C(nu) nu without forming the matrix.
  V5 coriolis(const V5& nu) const {
    const S u = nu[0], v = nu[1], w = nu[2], q = nu[3], r = nu[4];
    V5 out;
    out << mass[2] * w * q - mass[1] * v * r, mass[0] * u * r, -mass[0] * u * q,
        (mass[0] - mass[2]) * u * w, (mass[1] - mass[0]) * u * v;
    return out;
  }

  // D(nu) = diag(d_lin + d_quad |nu|), positive definite for positive coefficients.
  M5 D(const V5& nu) const { return (d_lin + d_quad.cwiseProduct(nu.cwiseAbs())).asDiagonal(); }
  V5 damping(const V5& nu) const {
    return (d_lin + d_quad.cwiseProduct(nu.cwiseAbs())).cwiseProduct(nu);
  }

  // Restoring forces g(eta): only the pitch moment of a neutrally buoyant vehicle, phi = 0.
  V5 gravity(const V5& eta) const {
    V5 g = V5::Zero();
    g[3] = restoring * std::sin(eta[3]);
    return g;
  }

  // nu_dot from (2) with the given total external force (tau + disturbance).
  V5 nu_dot(const V5& eta, const V5& nu, const V5& force) const {
    return (force - coriolis(nu) - damping(nu) - gravity(eta)).cwiseQuotient(mass);
  }
};

// J(eta), (3): the body-to-earth transformation with roll removed.
template <typename S>
Eigen::Matrix<S, 5, 5> kinematics_J(const Eigen::Matrix<S, 5, 1>& eta) {
  const S ct = std::cos(eta[3]), st = std::sin(eta[3]);
  const S cp = std::cos(eta[4]), sp = std::sin(eta[4]);
  Eigen::Matrix<S, 5, 5> j = Eigen::Matrix<S, 5, 5>::Zero();
  j(0, 0) = cp * ct;
  j(0, 1) = -sp;
  j(0, 2) = cp * st;
  j(1, 0) = sp * ct;
  j(1, 1) = cp;
  j(1, 2) = sp * st;
  j(2, 0) = -st;
  j(2, 2) = ct;
  j(3, 3) = S(1);
  j(4, 4) = S(1) / ct;
  return j;
}

// J^{-1}(eta): the position block is a rotation (inverse = transpose), the angular block is
// diag(1, cos theta). Requires |theta| < pi/2.
template <typename S>
Eigen::Matrix<S, 5, 5> kinematics_J_inv(const Eigen::Matrix<S, 5, 1>& eta) {
  Eigen::Matrix<S, 5, 5> j = kinematics_J(eta);
  Eigen::Matrix<S, 5, 5> inv = Eigen::Matrix<S, 5, 5>::Zero();
  inv.template topLeftCorner<3, 3>() = j.template topLeftCorner<3, 3>().transpose();
  inv(3, 3) = S(1);
  inv(4, 4) = std::cos(eta[3]);
  return inv;
}

// dJ/dt along eta_dot: dJ/dtheta * theta_dot + dJ/dpsi * psi_dot.
template <typename S>
Eigen::Matrix<S, 5, 5> kinematics_J_dot(const Eigen::Matrix<S, 5, 1>& eta,
                                        const Eigen::Matrix<S, 5, 1>& eta_dot) {
  const S ct = std::cos(eta[3]), st = std::sin(eta[3]);
  const S cp = std::cos(eta[4]), sp = std::sin(eta[4]);
  const S td = eta_dot[3], pd = eta_dot[4];
  Eigen::Matrix<S, 5, 5> jd = Eigen::Matrix<S, 5, 5>::Zero();
  jd(0, 0) = -sp * ct * pd - cp * st * td;
  jd(0, 1) = -cp * pd;
  jd(0, 2) = -sp * st * pd + cp * ct * td;
  jd(1, 0) = cp * ct * pd - sp * st * td;
  jd(1, 1) = -sp * pd;
  jd(1, 2) = cp * st * pd + sp * ct * td;
  jd(2, 0) = -ct * td;
  jd(2, 2) = -st * td;
  jd(4, 4) = st / (ct * ct) * td;
  return jd;
}

template <typename S>
ModelT<S> make_model(const Eigen::Matrix<S, 5, 1>& mass, const Eigen::Matrix<S, 5, 1>& d_lin,
                     const Eigen::Matrix<S, 5, 1>& d_quad, S restoring) {
  ModelT<S> m;
  m.mass = mass;
  m.d_lin = d_lin;
  m.d_quad = d_quad;
  m.restoring = restoring;
  return m;
}

using Model = ModelT<real_t>;

}  // namespace auv
