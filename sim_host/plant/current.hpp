// Earth-frame ocean current acting on the true vehicle (host truth only).
//
//   V_c(t) = mean + amplitude .* sin(2 pi t / period + phase)     (m/s, earth frame x, y, z)
//
// It enters the plant through the relative velocity nu_r = nu - [R^T(theta, psi) V_c; 0, 0]
// in the damping, D(nu_r) nu_r; inertia, Coriolis and the disturbance (26) keep using nu.
// That is the usual "irrotational current in the damping only" simplification: the
// added-mass Coriolis C_A(nu_r) nu_r and the Froude-Krylov term M_A R^T V_c' are neglected
// (our model does not split M into rigid-body and added mass; V_c' <= 2 pi |A| / period is
// small). Zero by default: the paper's sea has no current.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace auv::sim {

struct CurrentSpec {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();
  double period = 600.0;  // s, slow variation
  double phase = 0.0;     // rad

  bool active() const { return mean.squaredNorm() > 0 || amplitude.squaredNorm() > 0; }

  Eigen::Vector3d velocity(double t) const {
    return mean + amplitude * std::sin(2.0 * M_PI * t / period + phase);
  }

  // The current seen in the body frame, as a 5-DOF velocity [u_c v_c w_c 0 0]:
  // the transpose of the position block of J(eta) applied to V_c.
  template <typename V5>
  V5 body_velocity(double t, const V5& eta) const {
    const double ct = std::cos(eta[3]), st = std::sin(eta[3]);
    const double cp = std::cos(eta[4]), sp = std::sin(eta[4]);
    const Eigen::Vector3d vc = velocity(t);
    V5 out = V5::Zero();
    out[0] = cp * ct * vc[0] + sp * ct * vc[1] - st * vc[2];
    out[1] = -sp * vc[0] + cp * vc[1];
    out[2] = cp * st * vc[0] + sp * st * vc[1] + ct * vc[2];
    return out;
  }
};

}  // namespace auv::sim
