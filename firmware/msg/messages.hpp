// Typed messages between the controller and the world. These are exactly what crosses the
// vehicle's CAN bus (see docs/protocol.md); the in-process SIL hands the same structs over.
// Units: m, rad, m/s, rad/s, N, N m; time stamps in microseconds of the shared mission clock.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"

namespace auv {

using time_us = std::uint64_t;

// Double builds scale in double; float builds split off the whole seconds in integers, so the
// step needs no software double (the sum is within two float roundings of t * 1e-6).
inline real_t seconds(time_us t) {
  if (sizeof(real_t) == sizeof(double)) {
    return static_cast<real_t>(static_cast<double>(t) * 1e-6);
  }
  constexpr time_us kUsPerS = 1000000u;
  return static_cast<real_t>(t / kUsPerS) +
         static_cast<real_t>(static_cast<std::uint32_t>(t % kUsPerS)) * static_cast<real_t>(1e-6);
}
inline time_us micros(double s) {
  return static_cast<time_us>(s * 1e6 + 0.5);
}

// Navigation solution of one vehicle (from its INS/DVL/depth sensor fusion).
struct NavSolution {
  time_us stamp = 0;        // sample time
  Vec5 eta = Vec5::Zero();  // [x y z theta psi]  m, m, m, rad, rad
  Vec5 nu = Vec5::Zero();   // [u v w q r]        m/s, m/s, m/s, rad/s, rad/s
};

// Force and moment command to the thruster allocator.
struct ForceCommand {
  time_us stamp = 0;
  Vec5 tau = Vec5::Zero();  // [X Y Z M N]  N, N, N, N m, N m
};

// A vehicle's predicted pose trajectory, broadcast to its neighbours every control step:
// eta[k] is the prediction for stamp + k h, k = 0 .. length-1.
struct TrajectoryBroadcast {
  std::uint8_t vehicle_index = 0;  // 0-based sender
  std::uint8_t length = 0;         // samples used, <= kMaxHorizon + 1
  time_us stamp = 0;               // time of eta[0]
  time_us period = 0;              // sample spacing h
  std::array<Vec5, kMaxHorizon + 1> eta{};
};

}  // namespace auv
