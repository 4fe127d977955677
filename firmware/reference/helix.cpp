#include "firmware/reference/helix.hpp"

#include <cmath>

#include "firmware/core/math.hpp"

namespace auv {

HelixParams helix_params_paper() {
  HelixParams p;
  p.radius = R(35);
  p.angular_rate = kPi / R(200);
  p.climb_rate = R(-0.06);
  p.x_centre = R(0);
  p.y_centre = R(0);
  p.z0 = R(-6);
  return p;
}

Status validate(const HelixParams& p) {
  if (!std::isfinite(p.radius) || !std::isfinite(p.angular_rate) || !std::isfinite(p.climb_rate) ||
      !std::isfinite(p.x_centre) || !std::isfinite(p.y_centre) || !std::isfinite(p.z0)) {
    return Status::kNonFinite;
  }
  const real_t speed = p.radius * std::fabs(p.angular_rate);
  if (!(p.radius > R(0)) || !(speed >= kHelixMinHorizontalSpeed) || !(speed <= kHelixMaxSpeed) ||
      !(std::fabs(p.climb_rate) <= kHelixMaxSpeed)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

ReferenceSample helix_reference(const HelixParams& p, real_t t) {
  const real_t a = p.radius, w = p.angular_rate, c = p.climb_rate;
  const real_t cw = std::cos(w * t), sw = std::sin(w * t);

  // Position and its derivatives up to the third (needed for the angles' second derivative).
  const real_t x = p.x_centre + a * cw, y = p.y_centre + a * sw, z = p.z0 + c * t;
  const real_t xd = -a * w * sw, yd = a * w * cw, zd = c;
  const real_t xdd = -a * w * w * cw, ydd = -a * w * w * sw, zdd = R(0);
  const real_t xddd = a * w * w * w * sw, yddd = -a * w * w * w * cw, zddd = R(0);

  // psi = atan2(yd, xd):  psi' = (xd ydd - yd xdd) / h2,  h2 = xd^2 + yd^2.
  const real_t h2 = xd * xd + yd * yd;
  const real_t num_psi = xd * ydd - yd * xdd;
  const real_t num_psi_d = xd * yddd - yd * xddd;  // d/dt(xd ydd - yd xdd)
  const real_t h2_d = R(2) * (xd * xdd + yd * ydd);
  const real_t psi = std::atan2(yd, xd);
  const real_t psi_d = num_psi / h2;
  const real_t psi_dd = (num_psi_d * h2 - num_psi * h2_d) / (h2 * h2);

  // theta = atan2(-zd, h), h = sqrt(h2):  theta' = (h (-zdd) - (-zd) h') / (h2 + zd^2).
  const real_t h = std::sqrt(h2);
  const real_t h_d = (xd * xdd + yd * ydd) / h;
  const real_t h_dd = ((xdd * xdd + xd * xddd + ydd * ydd + yd * yddd) - h_d * h_d) / h;
  const real_t nz = -zd, nz_d = -zdd, nz_dd = -zddd;
  const real_t den = h2 + zd * zd;
  const real_t den_d = h2_d + R(2) * zd * zdd;
  const real_t num_th = h * nz_d - nz * h_d;
  const real_t num_th_d = h_d * nz_d + h * nz_dd - nz_d * h_d - nz * h_dd;
  const real_t theta = std::atan2(nz, h);
  const real_t theta_d = num_th / den;
  const real_t theta_dd = (num_th_d * den - num_th * den_d) / (den * den);

  ReferenceSample s;
  s.eta << x, y, z, theta, wrap_angle(psi);
  s.eta_dot << xd, yd, zd, theta_d, psi_d;
  s.eta_ddot << xdd, ydd, zdd, theta_dd, psi_dd;
  return s;
}

}  // namespace auv
