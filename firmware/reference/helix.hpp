// The virtual leader's reference trajectory: the helix of paper equation (27),
//   x_r = x_c + a cos(w t), y_r = y_c + a sin(w t), z_r = z0 + c t,
// with psi_r and theta_r taken from the path tangent (docs/paper_gaps.md):
//   psi_r = atan2(y_r', x_r'),  theta_r = atan2(-z_r', sqrt(x_r'^2 + y_r'^2))
// so that a vehicle moving along the tangent with w = 0 has z' = -U sin(theta).
// All derivatives are analytic.
#pragma once

#include "firmware/core/config.hpp"
#include "firmware/core/status.hpp"

namespace auv {

struct HelixParams {
  real_t radius;        // a (m)
  real_t angular_rate;  // w (rad/s); paper: pi/200
  real_t climb_rate;    // c (m/s); paper: -0.06
  real_t x_centre;      // (m)
  real_t y_centre;      // (m)
  real_t z0;            // (m); paper: -6
};

// Section 5.1 / (27).
HelixParams helix_params_paper();

// Limits of a usable helix: the tangent angles divide by the horizontal speed a |w|, so it
// must stay well away from 0; the leader must not outrun any vehicle by orders of magnitude.
inline constexpr real_t kHelixMinHorizontalSpeed = R(0.01);  // m/s
inline constexpr real_t kHelixMaxSpeed = R(50);              // m/s, horizontal and climb

// kOk if helix_reference() is finite and smooth for p at every time: every value finite,
// radius > 0, kHelixMinHorizontalSpeed <= a |w| <= kHelixMaxSpeed, |c| <= kHelixMaxSpeed.
// kNonFinite / kInvalidArgument otherwise.
Status validate(const HelixParams& p);

struct ReferenceSample {
  Vec5 eta;       // eta_r
  Vec5 eta_dot;   // d/dt eta_r
  Vec5 eta_ddot;  // d2/dt2 eta_r
};

// eta_r(t) and its first two derivatives. psi_r is wrapped to [-pi, pi).
ReferenceSample helix_reference(const HelixParams& p, real_t t);

}  // namespace auv
