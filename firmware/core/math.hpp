// Small numeric helpers shared by the core: angle wrapping, signed powers, finiteness.
#pragma once

#include <cmath>

#include "firmware/core/config.hpp"

namespace auv {

inline constexpr real_t kPi = R(3.14159265358979323846264338327950288L);

// Wraps an angle to [-pi, pi). Bounded: at most one fmod, no loop. fmod is exact and returns
// its argument unchanged when |a + pi| < 2 pi (nearly every error and reference angle), so that
// case skips the libm call with the same result bit for bit.
inline real_t wrap_angle(real_t a) {
  const real_t two_pi = R(2) * kPi;
  const real_t s = a + kPi;
  real_t w = s > -two_pi && s < two_pi ? s : std::fmod(s, two_pi);
  if (w < R(0)) w += two_pi;
  return w - kPi;
}

// Pose error eta - eta_ref with theta and psi wrapped, so a heading error never jumps by 2 pi.
inline Vec5 pose_error(const Vec5& eta, const Vec5& eta_ref) {
  Vec5 e = eta - eta_ref;
  e[kTheta] = wrap_angle(e[kTheta]);
  e[kPsi] = wrap_angle(e[kPsi]);
  return e;
}

// sign(x)|x|^a, written so that it is finite at x = 0 for every a >= 0.
inline real_t signed_pow(real_t x, real_t a) {
  if (x == R(0)) return R(0);
  const real_t m = std::pow(std::fabs(x), a);
  return x > R(0) ? m : -m;
}

inline bool all_finite(const Vec5& v) {
  for (int k = 0; k < 5; ++k) {
    if (!std::isfinite(v[k])) return false;
  }
  return true;
}

inline real_t clamp(real_t x, real_t lo, real_t hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

// Componentwise clip of v to [-limit, limit].
inline Vec5 clip(const Vec5& v, const Vec5& limit) {
  Vec5 out;
  for (int k = 0; k < 5; ++k) out[k] = clamp(v[k], -limit[k], limit[k]);
  return out;
}

}  // namespace auv
