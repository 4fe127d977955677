#include "firmware/formation/offset_schedule.hpp"

#include <cmath>

namespace auv {

namespace {

constexpr real_t kSpeedFactor = R(1.875);              // max S'
constexpr real_t kAccelFactor = R(5.773502691896258);  // max |S''| = 10 / sqrt 3

// The larger of the position and angle parts' Euclidean norms.
real_t size(const Vec5& d) {
  return std::fmax(d.head<3>().norm(), d.tail<2>().norm());
}

bool finite(const Vec5& v) {
  return v.allFinite();
}

// Blend weights S(tau), S'(tau) / T, S''(tau) / T^2 of change c at t.
struct Blend {
  real_t s, s_d, s_dd;
};
Blend blend(const OffsetChange& c, real_t t) {
  if (t <= c.start) return {R(0), R(0), R(0)};
  if (t >= c.start + c.duration || !(c.duration > R(0))) return {R(1), R(0), R(0)};
  const real_t T = c.duration, u = (t - c.start) / T;
  const real_t s = u * u * u * (R(10) + u * (R(-15) + R(6) * u));
  const real_t sd = R(30) * u * u * (R(1) - u) * (R(1) - u) / T;
  const real_t sdd = R(60) * u * (R(1) - u) * (R(1) - R(2) * u) / (T * T);
  return {s, sd, sdd};
}

}  // namespace

const char* to_string(ScheduleStatus s) {
  switch (s) {
    case ScheduleStatus::kOk:
      return "ok";
    case ScheduleStatus::kNonFinite:
      return "non-finite time, duration or offset";
    case ScheduleStatus::kTooManyChanges:
      return "too many formation changes";
    case ScheduleStatus::kOverlap:
      return "a change starts before the previous one ends";
    case ScheduleStatus::kTooFast:
      return "blend shorter than the offset velocity and acceleration bounds allow";
    case ScheduleStatus::kBadBounds:
      return "offset bounds not positive";
  }
  return "unknown";
}

real_t blend_duration(const Vec5& delta, const OffsetBounds& b) {
  const real_t d = size(delta);
  return std::fmax(kSpeedFactor * d / b.speed_max, std::sqrt(kAccelFactor * d / b.accel_max));
}

ScheduleStatus validate(const OffsetSchedule& s, const Vec5& d0,
                        const std::array<Vec5, kMaxNeighbours>& relative0, std::uint8_t neighbours,
                        const OffsetBounds& b) {
  if (!(b.speed_max > R(0)) || !(b.accel_max > R(0)) || !std::isfinite(b.speed_max) ||
      !std::isfinite(b.accel_max)) {
    return ScheduleStatus::kBadBounds;
  }
  if (s.count > kMaxFormationChanges) return ScheduleStatus::kTooManyChanges;
  if (neighbours > kMaxNeighbours) return ScheduleStatus::kTooManyChanges;
  const OffsetBounds rel{R(2) * b.speed_max, R(2) * b.accel_max};
  Vec5 d = d0;
  real_t free_from = R(0);
  for (std::uint8_t i = 0; i < s.count; ++i) {
    const OffsetChange& c = s.change[i];
    if (!std::isfinite(c.start) || !std::isfinite(c.duration) || !finite(c.offset)) {
      return ScheduleStatus::kNonFinite;
    }
    if (c.start < free_from || !(c.duration > R(0))) return ScheduleStatus::kOverlap;
    if (c.duration < blend_duration(c.offset - d, b)) return ScheduleStatus::kTooFast;
    for (std::uint8_t k = 0; k < neighbours; ++k) {
      if (!finite(c.relative[k])) return ScheduleStatus::kNonFinite;
      const Vec5& before = (i == 0) ? relative0[k] : s.change[i - 1].relative[k];
      if (c.duration < blend_duration(c.relative[k] - before, rel)) {
        return ScheduleStatus::kTooFast;
      }
    }
    d = c.offset;
    free_from = c.start + c.duration;
  }
  return ScheduleStatus::kOk;
}

OffsetSample offset_at(const OffsetSchedule& s, const Vec5& d0, real_t t) {
  OffsetSample out{d0, Vec5::Zero(), Vec5::Zero()};
  Vec5 before = d0;
  const std::uint8_t n = s.count < kMaxFormationChanges ? s.count : kMaxFormationChanges;
  for (std::uint8_t i = 0; i < n; ++i) {
    const OffsetChange& c = s.change[i];
    if (t <= c.start) break;
    const Blend w = blend(c, t);
    const Vec5 delta = c.offset - before;
    out.d = before + w.s * delta;
    out.d_dot = w.s_d * delta;
    out.d_ddot = w.s_dd * delta;
    before = c.offset;
  }
  return out;
}

Vec5 relative_at(const OffsetSchedule& s, const Vec5& relative0, std::uint8_t k, real_t t) {
  Vec5 out = relative0, before = relative0;
  if (k >= kMaxNeighbours) return out;
  const std::uint8_t n = s.count < kMaxFormationChanges ? s.count : kMaxFormationChanges;
  for (std::uint8_t i = 0; i < n; ++i) {
    const OffsetChange& c = s.change[i];
    if (t <= c.start) break;
    out = before + blend(c, t).s * (c.relative[k] - before);
    before = c.relative[k];
  }
  return out;
}

}  // namespace auv
