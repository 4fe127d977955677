#include "firmware/control/backstepping.hpp"

#include <cmath>

#include "firmware/core/math.hpp"

namespace auv {

BoxScale box_scale(const Vec5& ff, const Vec5& fb, const Vec5& limit) {
  return box_scale(ff, fb, Vec5(-limit), limit);
}

BoxScale box_scale(const Vec5& ff, const Vec5& fb, const Vec5& lo, const Vec5& hi) {
  BoxScale out{R(1), true};
  for (int k = 0; k < 5; ++k) {
    if (ff[k] > hi[k] || ff[k] < lo[k]) {
      out.ff_fits = false;
      out.s = R(0);
      continue;
    }
    const real_t full = ff[k] + fb[k];
    if (full <= hi[k] && full >= lo[k]) continue;
    // lo <= ff <= hi, ff + fb outside: the bound is crossed on the side of fb's sign.
    const real_t bound = fb[k] > R(0) ? hi[k] : lo[k];
    const real_t s = (bound - ff[k]) / fb[k];
    if (s < out.s) out.s = s < R(0) ? R(0) : s;
  }
  return out;
}

real_t lyapunov_position(const Vec5& e, const Vec5& lambda1) {
  return R(0.5) * e.dot(lambda1.cwiseProduct(e));
}

real_t lyapunov_position_rate(const Vec5& eta, const Vec5& e, const Vec5& nu, const Vec5& eta_r_dot,
                              const Vec5& lambda1) {
  const Vec5 eta_dot = kinematics_J(eta) * nu;
  return e.dot(lambda1.cwiseProduct(eta_dot - eta_r_dot));
}

VirtualVelocity position_virtual_law(const Vec5& eta, const Vec5& eta_dot, const Vec5& e,
                                     const Vec5& eta_r_dot, const Vec5& eta_r_ddot, const Vec5& kp,
                                     const Vec5& nu_max) {
  const Mat5 j_inv = kinematics_J_inv(eta);
  const Vec5 ff = j_inv * eta_r_dot;
  const Vec5 fb = -(j_inv * kp.cwiseProduct(e));
  const BoxScale bs = box_scale(ff, fb, nu_max);

  VirtualVelocity out;
  out.scale = bs.s;
  out.ff_fits = bs.ff_fits;
  const Vec5 earth = eta_r_dot - bs.s * kp.cwiseProduct(e);
  // Clipping after the scaling only removes rounding (an ulp past the bound) when ff fits.
  out.nu = clip(j_inv * earth, nu_max);
  // d/dt [J^-1 w] = -J^-1 J' J^-1 w + J^-1 w',  w' = eta_r'' - s Kp (eta' - eta_r').
  const Mat5 j_dot = kinematics_J_dot(eta, eta_dot);
  const Vec5 earth_dot = eta_r_ddot - bs.s * kp.cwiseProduct(eta_dot - eta_r_dot);
  out.nu_dot = -(j_inv * (j_dot * (j_inv * earth))) + j_inv * earth_dot;
  return out;
}

real_t lyapunov_velocity(const Vec5& ve, const Vec5& lambda2, real_t v_p) {
  return R(0.5) * ve.dot(lambda2.cwiseProduct(ve)) + v_p;
}

real_t lyapunov_velocity_rate_part(const Model& m, const Vec5& nu, const Vec5& ve,
                                   const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& tau,
                                   const Vec5& lambda2) {
  const Vec5 acc = (tau + tau_d_hat - m.coriolis(nu) - m.damping(nu)).cwiseQuotient(m.mass);
  return ve.dot(lambda2.cwiseProduct(acc - nu_d_dot));
}

VirtualForce velocity_virtual_law(const Model& m, const Vec5& nu, const Vec5& nu_d,
                                  const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& kv,
                                  const Vec5& tau_max) {
  return velocity_virtual_law(m, nu, nu_d, nu_d_dot, tau_d_hat, kv, Vec5(-tau_max), tau_max);
}

VirtualForce velocity_virtual_law(const Model& m, const Vec5& nu, const Vec5& nu_d,
                                  const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& kv,
                                  const Vec5& tau_lo, const Vec5& tau_hi) {
  const Vec5 ve = nu - nu_d;
  const Vec5 ff = m.coriolis(nu) + m.damping(nu) + m.mass.cwiseProduct(nu_d_dot) - tau_d_hat;
  const Vec5 fb = -(m.mass.cwiseProduct(kv.cwiseProduct(ve)));
  const BoxScale bs = box_scale(ff, fb, tau_lo, tau_hi);
  VirtualForce out;
  out.scale = bs.s;
  out.ff_fits = bs.ff_fits;
  // Exact-box guard against rounding.
  out.tau = Vec5(ff + bs.s * fb).cwiseMax(tau_lo).cwiseMin(tau_hi);
  return out;
}

}  // namespace auv
