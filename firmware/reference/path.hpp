// The virtual leader's reference path: the helix (27) or a route of straight lines and smooth
// turns, flown along with a time law and a depth profile. One type, ReferencePath, so the
// controller follows whichever path the configuration (or a mission) gives it.
//
// A route is a planar curve parametrised by horizontal arc length s, built of segments whose
// curvature goes smoothly from k0 to k1 (kappa(s) = k0 + (k1 - k0) S(s / L), S the quintic
// smoothstep 6u^5 - 15u^4 + 10u^3, S' = S'' = 0 at both ends). Lines (k0 = k1 = 0) and arcs
// (k0 = k1) are the special cases; a turn is ramp-in, arc, ramp-out, so curvature and its
// derivative are continuous at every join and the leader's acceleration is continuous (a bare
// line-arc join would jump by v^2 / R). Depth z(s) moves between knots with the same
// smoothstep. psi_r and theta_r follow the tangent, as for the helix:
//   psi_r = heading(s),  theta_r = atan(-dz/ds).
// Fixed size, no heap, every loop bounded by a compile-time maximum.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"
#include "firmware/reference/helix.hpp"

namespace auv {

// Route size: the simulator's 10 waypoints by default; an MCU build may lower it to what its
// missions need (toolchain/arm-none-eabi-cortex-m7.cmake: AUV_MAX_WAYPOINTS), since every
// ControllerConfig copy holds the compiled segments. Longer routes are refused.
#ifndef AUV_MAX_WAYPOINTS
#define AUV_MAX_WAYPOINTS 10
#endif
inline constexpr std::size_t kMaxWaypoints = AUV_MAX_WAYPOINTS;
inline constexpr std::size_t kMaxPathSegments = 4 * kMaxWaypoints - 7;  // legs + 3 per corner
inline constexpr std::size_t kMaxDepthKnots = 8;
// Heading change above which a corner is refused outright (a hairpin needs a U-turn leg).
inline constexpr real_t kMaxCornerAngle = R(2.9670597283903604);  // 170 deg

// Why a path was refused. kOk: usable at every time.
enum class PathStatus : std::uint8_t {
  kOk = 0,
  kNonFinite,               // a waypoint, radius, speed, knot or helix parameter is NaN or Inf
  kTooFewWaypoints,         // fewer than 2
  kTooManyWaypoints,        // more than kMaxWaypoints (or depth knots above kMaxDepthKnots)
  kCoincidentWaypoints,     // two consecutive waypoints closer than 1 mm
  kCornerTooSharp,          // heading change above kMaxCornerAngle
  kLegTooShort,             // the turns at both ends of a leg do not fit on it at this radius
  kTurnRateAboveBox,        // top speed (cruise or start) x curvature above the yaw-rate limit
  kSpeedAboveBox,           // 3-D speed at the top speed above the speed limit
  kSpeedTooLow,             // cruise speed <= 0 (the tangent angles need motion)
  kAccelerationAboveLimit,  // the time law's speed ramp accelerates faster than allowed
  kBadTurnGeometry,         // turn radius <= 0 or ramp length < 0
  kBadDepthProfile,         // no knot, knots not increasing in s by more than 1 mm
  kDepthOutsideBox,         // a depth knot outside [z_min, z_max]
  kClimbAboveBox,           // path pitch above theta_max or pitch rate above its limit
  kBadHelix,                // validate(HelixParams) refused the helix
  kUnknownKind,             // the path kind is not one this firmware knows
};

const char* to_string(PathStatus s);

// What the fleet can fly: the share of the velocity box a path may use (the rest is left to
// the formation and disturbance corrections), derived from the controller's limits.
struct PathLimits {
  real_t speed_max;       // m/s, 3-D speed of the leader
  real_t yaw_rate_max;    // rad/s
  real_t pitch_rate_max;  // rad/s
  real_t pitch_max;       // rad, |theta_r|
  real_t accel_max;       // m/s^2, along the path (time law)
  real_t z_min;           // m
  real_t z_max;           // m
};

// s(t): speed ramps smoothly (smoothstep) from start_speed at t = 0 to cruise_speed at
// t = ramp_time, then stays; before t = 0 it extrapolates at start_speed. ramp_time = 0 gives
// a constant speed (the helix's law).
struct TimeLaw {
  real_t cruise_speed = R(1);  // m/s, horizontal
  real_t start_speed = R(1);   // m/s
  real_t ramp_time = R(0);     // s
};

struct DepthProfile {
  std::uint8_t count = 1;
  std::array<real_t, kMaxDepthKnots> s{};  // horizontal arc length of each knot (m)
  std::array<real_t, kMaxDepthKnots> z{};  // depth (m, z up as in (27)); constant outside
};

// The description a mission computer sends: waypoints, turn shape, time law, depth.
struct RouteSpec {
  std::uint8_t count = 0;
  std::array<real_t, kMaxWaypoints> x{};
  std::array<real_t, kMaxWaypoints> y{};
  real_t turn_radius = R(10);  // m, radius of each turn's constant-curvature part
  real_t ramp_length = R(5);   // m, curvature ramp at each end of a turn
  TimeLaw law{};
  DepthProfile depth{};
};

// A lawnmower survey: line_count parallel lines of line_length along `heading`, line_spacing
// apart, joined at alternate ends; first turn to the left if turn_left.
struct LawnmowerSpec {
  real_t x0 = R(0), y0 = R(0);
  real_t heading = R(0);  // rad
  real_t line_length = R(100);
  real_t line_spacing = R(30);
  std::uint8_t line_count = 4;
  bool turn_left = true;
};

struct PathSegment {
  real_t s0;      // arc length at the segment's start
  real_t length;  // L
  real_t x0, y0, psi0;
  real_t k0, k1;  // curvature at start and end (1/m, positive turning left)
};

// A route compiled into segments (what the controller evaluates).
struct RoutePath {
  std::uint8_t count = 0;
  std::array<PathSegment, kMaxPathSegments> segment{};
  real_t length = R(0);
  TimeLaw law{};
  DepthProfile depth{};
};

enum class PathKind : std::uint8_t { kHelix = 0, kRoute = 1 };

struct ReferencePath {
  PathKind kind = PathKind::kHelix;
  HelixParams helix{};
  RoutePath route{};
};

ReferencePath helix_path(const HelixParams& h);

// Fills out->x, y, count with the survey's corners (2 per line). kTooManyWaypoints if they do
// not fit, kNonFinite / kBadTurnGeometry (length or spacing <= 0) otherwise refused.
PathStatus lawnmower_waypoints(const LawnmowerSpec& l, RouteSpec* out);

// Compiles and validates a route. *out is written only on kOk.
PathStatus build_route(const RouteSpec& spec, const PathLimits& lim, ReferencePath* out);

// Checks a (compiled) path against the limits: finite segments, curvature, speed, climb.
PathStatus validate(const ReferencePath& p, const PathLimits& lim);

// Largest |curvature| of a compiled route (1/m).
real_t max_curvature(const RoutePath& r);

// eta_r(t) and its first two derivatives; psi_r wrapped to [-pi, pi). For the helix this is
// helix_reference() exactly.
ReferenceSample reference_at(const ReferencePath& p, real_t t);

// The time law: s, s', s'' at t.
struct PathProgress {
  real_t s, s_dot, s_ddot;
};
PathProgress progress(const TimeLaw& law, real_t t);

}  // namespace auv
