// Deterministic random vectors for property tests (fixed seeds: failures reproduce).
#pragma once

#include <cstdint>
#include <limits>

#include "firmware/core/config.hpp"
#include "sim_host/runner/rng.hpp"

namespace auv::test {

inline Vec5 random_vec5(sim::Rng& rng, const Vec5& lo, const Vec5& hi) {
  Vec5 v;
  for (int k = 0; k < 5; ++k) {
    v[k] = static_cast<real_t>(rng.uniform(static_cast<double>(lo[k]), static_cast<double>(hi[k])));
  }
  return v;
}

inline Vec5 random_pose(sim::Rng& rng) {
  Vec5 lo, hi;
  lo << R(-50), R(-50), R(-30), R(-1.2), R(-3.14);
  hi << R(50), R(50), R(10), R(1.2), R(3.14);
  return random_vec5(rng, lo, hi);
}

inline Vec5 random_velocity(sim::Rng& rng) {
  Vec5 lo, hi;
  lo << R(-2), R(-1.2), R(-0.7), R(-0.3), R(-0.5);
  hi << R(2), R(1.2), R(0.7), R(0.3), R(0.5);
  return random_vec5(rng, lo, hi);
}

// Tolerance scaled to the build's scalar: k * machine epsilon * magnitude.
inline double tol(double magnitude, double k = 64.0) {
  return k * static_cast<double>(std::numeric_limits<real_t>::epsilon()) *
         (magnitude > 1 ? magnitude : 1);
}

}  // namespace auv::test
