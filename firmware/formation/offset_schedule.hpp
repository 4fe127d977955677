// Formation changes in flight: at a change's start time the offsets d_ir (and with them the
// relative offsets d_ij = d_ir - d_jr) blend to new values along the quintic smoothstep
//   d(t) = d_a + (d_b - d_a) S(tau),  tau = (t - start) / T,  S = 6 tau^5 - 15 tau^4 + 10 tau^3,
// whose velocity and acceleration are zero at both ends and peak at 1.875 |D| / T and
// (10 / sqrt 3) |D| / T^2 (D = d_b - d_a). The blend duration T is shared by the fleet (so the
// relative offsets blend along the same S) and must be at least blend_duration(D) for every
// vehicle's own change. Fixed size, no heap.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"

namespace auv {

inline constexpr std::size_t kMaxFormationChanges = 2;

struct OffsetChange {
  real_t start = R(0);                          // s
  real_t duration = R(0);                       // s, T
  Vec5 offset = Vec5::Zero();                   // this vehicle's new d_ir
  std::array<Vec5, kMaxNeighbours> relative{};  // new d_ij, per neighbour slot
};

struct OffsetSchedule {
  std::uint8_t count = 0;  // 0: the offsets never change
  std::array<OffsetChange, kMaxFormationChanges> change{};
};

// What an offset may do (position part in m/s, m/s^2; angle part in rad/s, rad/s^2).
struct OffsetBounds {
  real_t speed_max;
  real_t accel_max;
};

enum class ScheduleStatus : std::uint8_t {
  kOk = 0,
  kNonFinite,       // a time, duration or offset is NaN or Inf
  kTooManyChanges,  // count > kMaxFormationChanges
  kOverlap,         // a change starts before the previous one has ended, or before t = 0
  kTooFast,         // duration below blend_duration() of an offset it moves
  kBadBounds,       // bounds not positive and finite
};

const char* to_string(ScheduleStatus s);

// Shortest T whose blend of `delta` keeps the offset velocity and acceleration in the bounds:
// max(1.875 |D| / v, sqrt(5.7735 |D| / a)), |D| the larger of the position and angle parts.
real_t blend_duration(const Vec5& delta, const OffsetBounds& b);

// Checks a schedule for a vehicle whose offset starts at d0 and whose neighbour slots start
// at relative0[0 .. neighbours): relative offsets may move at twice the bounds (both ends move).
ScheduleStatus validate(const OffsetSchedule& s, const Vec5& d0,
                        const std::array<Vec5, kMaxNeighbours>& relative0, std::uint8_t neighbours,
                        const OffsetBounds& b);

struct OffsetSample {
  Vec5 d, d_dot, d_ddot;
};

// This vehicle's offset and its derivatives at t.
OffsetSample offset_at(const OffsetSchedule& s, const Vec5& d0, real_t t);

// Neighbour slot k's relative offset at t.
Vec5 relative_at(const OffsetSchedule& s, const Vec5& relative0, std::uint8_t k, real_t t);

}  // namespace auv
