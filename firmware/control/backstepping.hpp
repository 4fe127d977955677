// The Lyapunov-based backstepping laws of the paper, used three ways: as the stability
// constraints of both MPC layers, as the controller's fallback, and as the first closed loop.
//
//   (12) V_p = 1/2 e^T L1 e,                  e = eta - eta_ir (angles wrapped)
//   (14) nu_vir = J^-1(eta) (eta_r' - Kp e)   =>  (15) V_p' = -e^T L1 Kp e
//   (19) V_v = 1/2 ve^T L2 ve + V_p,          ve = nu - nu_d
//   (21) tau_vir = C nu + D nu + M nu_d' - M Kv ve - tau_d_hat
//                                             =>  (22) V_v' = -ve^T L2 Kv ve - e^T L1 Kp e
//
// Bounded laws (a documented deviation from the paper, see docs/model.md): the feedback term
// is scaled by the largest s in [0, 1] that keeps the law inside its box, so V' = -s(...) < 0
// while the feed-forward part fits the box. Plain clipping would not guarantee V' < 0.
#pragma once

#include "firmware/core/config.hpp"
#include "firmware/model/auv_model.hpp"

namespace auv {

struct BacksteppingGains {
  Vec5 kp;       // K_p diagonal
  Vec5 kv;       // K_v diagonal
  Vec5 lambda1;  // Lambda_1 diagonal
  Vec5 lambda2;  // Lambda_2 diagonal
};

// Largest s in [0, 1] with |ff + s fb|_k <= limit_k for every k. `ff_fits` is false when the
// feed-forward alone breaks the box (then s = 0 and the caller must clip).
struct BoxScale {
  real_t s;
  bool ff_fits;
};
BoxScale box_scale(const Vec5& ff, const Vec5& fb, const Vec5& limit);
// The same for a general box lo <= ff + s fb <= hi (lo <= hi).
BoxScale box_scale(const Vec5& ff, const Vec5& fb, const Vec5& lo, const Vec5& hi);

// (12)
real_t lyapunov_position(const Vec5& e, const Vec5& lambda1);
// (13) V_p' for a given body velocity nu: e^T L1 (J(eta) nu - eta_r').
real_t lyapunov_position_rate(const Vec5& eta, const Vec5& e, const Vec5& nu, const Vec5& eta_r_dot,
                              const Vec5& lambda1);

struct VirtualVelocity {
  Vec5 nu;       // nu_vir (bounded if a limit was given)
  Vec5 nu_dot;   // its time derivative along the measured motion, with s held fixed
  real_t scale;  // s: 1 when the unbounded law (14) fits the box
  bool ff_fits;  // J^-1 eta_r' fits the velocity box (Theorem 2's premise, per step)
};

// (14), bounded: nu_vir = J^-1 (eta_r' - s Kp e). eta_dot is the measured J(eta) nu.
// Pass nu_max = +inf components for the unbounded law.
VirtualVelocity position_virtual_law(const Vec5& eta, const Vec5& eta_dot, const Vec5& e,
                                     const Vec5& eta_r_dot, const Vec5& eta_r_ddot, const Vec5& kp,
                                     const Vec5& nu_max);

// (19)
real_t lyapunov_velocity(const Vec5& ve, const Vec5& lambda2, real_t v_p);
// The velocity part of (20) for a force tau: ve^T L2 [M^-1 (tau + tau_d - C nu - D nu) - nu_d'].
// The paper's (22) adds V_p' evaluated along the virtual law, (15).
real_t lyapunov_velocity_rate_part(const Model& m, const Vec5& nu, const Vec5& ve,
                                   const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& tau,
                                   const Vec5& lambda2);

struct VirtualForce {
  Vec5 tau;
  real_t scale;
  bool ff_fits;
};

// (21), bounded: tau = [C nu + D nu + M nu_d' - tau_d_hat] - s M Kv ve, then clipped to tau_max
// if the feed-forward alone does not fit.
VirtualForce velocity_virtual_law(const Model& m, const Vec5& nu, const Vec5& nu_d,
                                  const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& kv,
                                  const Vec5& tau_max);
// The same, scaled and clipped into a general force box tau_lo <= tau <= tau_hi (e.g. the
// velocity layer's admissible first-input box).
VirtualForce velocity_virtual_law(const Model& m, const Vec5& nu, const Vec5& nu_d,
                                  const Vec5& nu_d_dot, const Vec5& tau_d_hat, const Vec5& kv,
                                  const Vec5& tau_lo, const Vec5& tau_hi);

}  // namespace auv
