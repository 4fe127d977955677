// The earth-frame model (5)-(7) that the extended state observers are built on.
//
// From eta_dot = J nu and M* nu_dot + C*(nu) nu + D*(nu) nu = tau + tau_d (4):
//   eta_ddot = J nu_dot + J_dot nu = J M*^-1 (tau + tau_d - C* nu - D* nu) + J_dot nu.
// With mu = eta_dot (so nu = J^-1 mu) this is (6):
//   mu_dot = -f(mu) mu + M_eta^-1 J^-T tau + d, where
//   f(mu) mu       = J M*^-1 (C*(nu) + D*(nu)) nu - J_dot nu,
//   M_eta^-1 J^-T  = J M*^-1,                 d = J M*^-1 tau_d.
// Check against the paper's definitions: M_eta^-1 = J M*^-1 J^T, so
//   M_eta^-1 (C_eta + D_eta) mu = J M*^-1 J^T J^-T [C* - M* J^-1 J_dot + D*] J^-1 mu
//                               = J M*^-1 (C* + D*) nu - J_dot nu,
// i.e. the -M* J^-1 J_dot term of C_eta becomes the -J_dot nu above. (docs/observer.md)
#pragma once

#include "firmware/core/config.hpp"
#include "firmware/model/auv_model.hpp"

namespace auv {

// f(mu) mu at pose eta (only theta and psi of eta matter).
inline Vec5 extended_drift(const Model& m, const Vec5& eta, const Vec5& mu) {
  const Mat5 j = kinematics_J(eta);
  const Vec5 nu = kinematics_J_inv(eta) * mu;
  const Vec5 body = (m.coriolis(nu) + m.damping(nu)).cwiseQuotient(m.mass);
  Vec5 out;
  out.noalias() = j * body;
  out.noalias() -= kinematics_J_dot(eta, mu) * nu;
  return out;
}

// J M*^-1 v: maps a body-frame force (tau or tau_d) to an earth-frame acceleration.
inline Vec5 earth_acceleration(const Model& m, const Vec5& eta, const Vec5& body_force) {
  Vec5 out;
  out.noalias() = kinematics_J(eta) * body_force.cwiseQuotient(m.mass);
  return out;
}

// M* J^-1 d: the body-frame force whose earth-frame acceleration is d (inverse of the above).
inline Vec5 body_force(const Model& m, const Vec5& eta, const Vec5& earth_accel) {
  Vec5 out;
  out.noalias() = kinematics_J_inv(eta) * earth_accel;
  return out.cwiseProduct(m.mass);
}

}  // namespace auv
