#include "firmware/reference/path.hpp"

#include <cmath>

#include "firmware/core/math.hpp"

namespace auv {

namespace {

// Quintic smoothstep and its derivatives; I(u) = integral_0^u S.
real_t smooth(real_t u) {
  return u * u * u * (R(10) + u * (R(-15) + R(6) * u));
}
real_t smooth_d(real_t u) {
  return R(30) * u * u * (R(1) - u) * (R(1) - u);
}
real_t smooth_dd(real_t u) {
  return R(60) * u * (R(1) - u) * (R(1) - R(2) * u);
}
real_t smooth_ddd(real_t u) {
  return R(60) - R(360) * u + R(360) * u * u;
}
real_t smooth_int(real_t u) {
  const real_t u2 = u * u;
  return u2 * u2 * (R(2.5) + u * (R(-3) + u));
}
// max |S'| and max |S''| over [0, 1].
constexpr real_t kSmoothDMax = R(1.875);
constexpr real_t kSmoothDdMax = R(5.773502691896258);  // 10 / sqrt(3)

bool finite(real_t v) {
  return std::isfinite(v);
}

// Curvature, its s-derivative and heading of segment g at local arc length w.
struct LocalCurve {
  real_t kappa, kappa_s, psi;
};
LocalCurve curve(const PathSegment& g, real_t w) {
  LocalCurve c;
  if (g.k0 == g.k1) {
    c.kappa = g.k0;
    c.kappa_s = R(0);
    c.psi = g.psi0 + g.k0 * w;
    return c;
  }
  const real_t u = w / g.length, dk = g.k1 - g.k0;
  c.kappa = g.k0 + dk * smooth(u);
  c.kappa_s = dk * smooth_d(u) / g.length;
  c.psi = g.psi0 + g.k0 * w + dk * g.length * smooth_int(u);
  return c;
}

// Position on segment g at local arc length w: closed form for lines and arcs, Gauss-Legendre
// quadrature of (cos psi, sin psi) on ramps (psi is a degree-6 polynomial in w there and turns
// by at most |k| L / 2).
void position(const PathSegment& g, real_t w, real_t* x, real_t* y) {
  if (g.k0 == g.k1) {
    if (g.k0 == R(0)) {
      *x = g.x0 + w * std::cos(g.psi0);
      *y = g.y0 + w * std::sin(g.psi0);
    } else {
      const real_t p1 = g.psi0 + g.k0 * w;
      *x = g.x0 + (std::sin(p1) - std::sin(g.psi0)) / g.k0;
      *y = g.y0 - (std::cos(p1) - std::cos(g.psi0)) / g.k0;
    }
    return;
  }
  static constexpr real_t node[5] = {R(-0.9061798459386640), R(-0.5384693101056831), R(0),
                                     R(0.5384693101056831), R(0.9061798459386640)};
  static constexpr real_t weight[5] = {R(0.2369268850561891), R(0.4786286704993665),
                                       R(0.5688888888888889), R(0.4786286704993665),
                                       R(0.2369268850561891)};
  // Four panels of 5-point Gauss-Legendre: the rule's error falls as (panel turn)^10, so with
  // the turn split in four it is far below the float resolution (one panel: ~1e-6 m/s in the
  // derivative of a 0.4 rad ramp, more than central differences of the test resolve).
  constexpr int kPanels = 4;
  const real_t hw = R(0.5) * w / static_cast<real_t>(kPanels);  // half width of a panel
  real_t sx = R(0), sy = R(0);
  for (int k = 0; k < kPanels; ++k) {
    const real_t mid = hw * static_cast<real_t>(2 * k + 1);
    for (int i = 0; i < 5; ++i) {
      const real_t psi = curve(g, mid + hw * node[i]).psi;
      sx += weight[i] * std::cos(psi);
      sy += weight[i] * std::sin(psi);
    }
  }
  *x = g.x0 + hw * sx;
  *y = g.y0 + hw * sy;
}

// Appends a segment ending where the previous one ends.
bool append(RoutePath* r, real_t length, real_t k0, real_t k1, real_t x0, real_t y0, real_t psi0) {
  if (r->count >= kMaxPathSegments) return false;
  PathSegment& g = r->segment[r->count];
  g.s0 = r->length;
  g.length = length;
  g.x0 = x0;
  g.y0 = y0;
  g.psi0 = psi0;
  g.k0 = k0;
  g.k1 = k1;
  r->length += length;
  ++r->count;
  return true;
}

// A turn by `delta` (signed): ramp-in, arc, ramp-out. Its curvature and lengths.
struct Turn {
  real_t kappa, ramp, arc;
};
Turn plan_turn(real_t delta, real_t radius, real_t ramp) {
  Turn t;
  const real_t sgn = delta < R(0) ? R(-1) : R(1);
  // The two half-ramps turn by kappa * ramp together; the arc does the rest.
  if (std::fabs(delta) * radius >= ramp) {
    t.kappa = sgn / radius;
    t.ramp = ramp;
    t.arc = std::fabs(delta) * radius - ramp;
  } else {  // a small corner: ramps only, at a lower curvature
    t.ramp = ramp;
    t.arc = R(0);
    t.kappa = delta / ramp;
  }
  return t;
}

// Distances from the corner to the turn's start (along the entry leg) and end (exit leg).
void turn_setback(const Turn& t, real_t delta, real_t* d_in, real_t* d_out) {
  RoutePath tmp;
  real_t x = R(0), y = R(0), psi = R(0);
  const real_t len[3] = {t.ramp, t.arc, t.ramp};
  const real_t k0[3] = {R(0), t.kappa, t.kappa};
  const real_t k1[3] = {t.kappa, t.kappa, R(0)};
  for (int i = 0; i < 3; ++i) {
    if (!(len[i] > R(0))) continue;
    (void)append(&tmp, len[i], k0[i], k1[i], x, y, psi);
    const PathSegment& g = tmp.segment[tmp.count - 1];
    position(g, g.length, &x, &y);
    psi = curve(g, g.length).psi;
  }
  const real_t sd = std::sin(delta);
  *d_in = x - y * std::cos(delta) / sd;
  *d_out = std::fabs(y / sd);
}

// The fastest the law goes: it ramps monotonically between its start and cruise speeds, and a
// ramp may slow down, so the turn-rate, pitch-rate and 3-D speed checks use the larger.
real_t top_speed(const TimeLaw& law) {
  return std::fmax(law.cruise_speed, law.start_speed);
}

PathStatus check_law(const TimeLaw& law, const PathLimits& lim) {
  if (!finite(law.cruise_speed) || !finite(law.start_speed) || !finite(law.ramp_time)) {
    return PathStatus::kNonFinite;
  }
  if (!(law.cruise_speed > R(0)) || law.start_speed < R(0) || law.ramp_time < R(0)) {
    return PathStatus::kSpeedTooLow;
  }
  if (law.cruise_speed > lim.speed_max || law.start_speed > lim.speed_max) {
    return PathStatus::kSpeedAboveBox;
  }
  if (law.ramp_time > R(0) &&
      kSmoothDMax * std::fabs(law.cruise_speed - law.start_speed) / law.ramp_time > lim.accel_max) {
    return PathStatus::kAccelerationAboveLimit;
  }
  if (law.ramp_time == R(0) && law.start_speed != law.cruise_speed) {
    return PathStatus::kAccelerationAboveLimit;  // a speed step
  }
  return PathStatus::kOk;
}

PathStatus check_depth(const DepthProfile& d, real_t speed, const PathLimits& lim) {
  if (d.count < 1) return PathStatus::kBadDepthProfile;
  if (d.count > kMaxDepthKnots) return PathStatus::kTooManyWaypoints;
  for (std::uint8_t i = 0; i < d.count; ++i) {
    if (!finite(d.s[i]) || !finite(d.z[i])) return PathStatus::kNonFinite;
    if (d.z[i] < lim.z_min || d.z[i] > lim.z_max) return PathStatus::kDepthOutsideBox;
  }
  real_t slope_max = R(0);
  for (std::uint8_t i = 0; i + 1 < d.count; ++i) {
    // At least 1 mm apart (as waypoints): closer knots at one depth passed every slope check
    // and their 0 / (ds * ds) made the pitch rate NaN.
    const real_t ds = d.s[i + 1] - d.s[i];
    if (!(ds > R(1e-3))) return PathStatus::kBadDepthProfile;
    const real_t dz = std::fabs(d.z[i + 1] - d.z[i]);
    if (kSmoothDMax * dz / ds > slope_max) slope_max = kSmoothDMax * dz / ds;
    // Pitch rate: |theta'| <= |z_ss| s' (1 + z_s^2 >= 1).
    if (kSmoothDdMax * dz / (ds * ds) * speed > lim.pitch_rate_max) {
      return PathStatus::kClimbAboveBox;
    }
  }
  if (std::atan(slope_max) > lim.pitch_max) return PathStatus::kClimbAboveBox;
  if (speed * std::sqrt(R(1) + slope_max * slope_max) > lim.speed_max) {
    return PathStatus::kSpeedAboveBox;
  }
  return PathStatus::kOk;
}

struct DepthSample {
  real_t z, z_s, z_ss, z_sss;
};
DepthSample depth_at(const DepthProfile& d, real_t s) {
  DepthSample out{d.z[0], R(0), R(0), R(0)};
  const std::uint8_t n = d.count < kMaxDepthKnots ? d.count : kMaxDepthKnots;
  if (n == 0) return out;
  if (s >= d.s[n - 1]) {
    out.z = d.z[n - 1];
    return out;
  }
  for (std::uint8_t i = 0; i + 1 < n; ++i) {
    if (s >= d.s[i] && s < d.s[i + 1]) {
      const real_t ds = d.s[i + 1] - d.s[i], dz = d.z[i + 1] - d.z[i];
      const real_t u = (s - d.s[i]) / ds;
      out.z = d.z[i] + dz * smooth(u);
      out.z_s = dz * smooth_d(u) / ds;
      out.z_ss = dz * smooth_dd(u) / (ds * ds);
      out.z_sss = dz * smooth_ddd(u) / (ds * ds * ds);
      return out;
    }
  }
  return out;  // before the first knot
}

}  // namespace

const char* to_string(PathStatus s) {
  switch (s) {
    case PathStatus::kOk:
      return "ok";
    case PathStatus::kNonFinite:
      return "non-finite value";
    case PathStatus::kTooFewWaypoints:
      return "fewer than 2 waypoints";
    case PathStatus::kTooManyWaypoints:
      return "too many waypoints or depth knots";
    case PathStatus::kCoincidentWaypoints:
      return "two consecutive waypoints coincide";
    case PathStatus::kCornerTooSharp:
      return "corner sharper than 170 deg";
    case PathStatus::kLegTooShort:
      return "leg too short for the turns at its ends";
    case PathStatus::kTurnRateAboveBox:
      return "turn rate (speed / turn radius) above the yaw-rate box";
    case PathStatus::kSpeedAboveBox:
      return "speed above the velocity box";
    case PathStatus::kSpeedTooLow:
      return "cruise speed not positive";
    case PathStatus::kAccelerationAboveLimit:
      return "speed ramp accelerates faster than allowed";
    case PathStatus::kBadTurnGeometry:
      return "turn radius, ramp length, line length or spacing not positive";
    case PathStatus::kBadDepthProfile:
      return "depth knots not strictly increasing";
    case PathStatus::kDepthOutsideBox:
      return "depth outside the depth box";
    case PathStatus::kClimbAboveBox:
      return "climb angle or pitch rate above the box";
    case PathStatus::kBadHelix:
      return "helix refused";
    case PathStatus::kUnknownKind:
      return "unknown path kind";
  }
  return "unknown";
}

ReferencePath helix_path(const HelixParams& h) {
  ReferencePath p;
  p.kind = PathKind::kHelix;
  p.helix = h;
  return p;
}

PathStatus lawnmower_waypoints(const LawnmowerSpec& l, RouteSpec* out) {
  if (!finite(l.x0) || !finite(l.y0) || !finite(l.heading) || !finite(l.line_length) ||
      !finite(l.line_spacing)) {
    return PathStatus::kNonFinite;
  }
  if (!(l.line_length > R(0)) || !(l.line_spacing > R(0))) return PathStatus::kBadTurnGeometry;
  if (l.line_count < 1) return PathStatus::kTooFewWaypoints;
  if (2u * l.line_count > kMaxWaypoints) return PathStatus::kTooManyWaypoints;
  const real_t ax = std::cos(l.heading), ay = std::sin(l.heading);
  const real_t side = l.turn_left ? R(1) : R(-1);
  const real_t nx = -ay * side, ny = ax * side;  // towards the next line
  for (std::uint8_t i = 0; i < l.line_count; ++i) {
    const real_t off = static_cast<real_t>(i) * l.line_spacing;
    const real_t a = (i % 2 == 0) ? R(0) : l.line_length;
    const real_t b = (i % 2 == 0) ? l.line_length : R(0);
    out->x[2 * i] = l.x0 + a * ax + off * nx;
    out->y[2 * i] = l.y0 + a * ay + off * ny;
    out->x[2 * i + 1] = l.x0 + b * ax + off * nx;
    out->y[2 * i + 1] = l.y0 + b * ay + off * ny;
  }
  out->count = static_cast<std::uint8_t>(2 * l.line_count);
  return PathStatus::kOk;
}

PathStatus build_route(const RouteSpec& spec, const PathLimits& lim, ReferencePath* out) {
  if (spec.count > kMaxWaypoints) return PathStatus::kTooManyWaypoints;
  if (spec.count < 2) return PathStatus::kTooFewWaypoints;
  for (std::uint8_t i = 0; i < spec.count; ++i) {
    if (!finite(spec.x[i]) || !finite(spec.y[i])) return PathStatus::kNonFinite;
  }
  if (!finite(spec.turn_radius) || !finite(spec.ramp_length)) return PathStatus::kNonFinite;
  if (!(spec.turn_radius > R(0)) || spec.ramp_length < R(0)) return PathStatus::kBadTurnGeometry;
  PathStatus st = check_law(spec.law, lim);
  if (st != PathStatus::kOk) return st;
  const std::uint8_t n = spec.count;
  std::array<real_t, kMaxWaypoints> leg_len{}, leg_dir{};
  for (std::uint8_t i = 0; i + 1 < n; ++i) {
    const real_t dx = spec.x[i + 1] - spec.x[i], dy = spec.y[i + 1] - spec.y[i];
    leg_len[i] = std::sqrt(dx * dx + dy * dy);
    if (!(leg_len[i] > R(1e-3))) return PathStatus::kCoincidentWaypoints;
    leg_dir[i] = std::atan2(dy, dx);
  }
  // Corner i (at waypoint i, 1 <= i <= n - 2): heading change, turn shape and setbacks.
  std::array<Turn, kMaxWaypoints> turn{};
  std::array<real_t, kMaxWaypoints> delta{}, d_in{}, d_out{};
  for (std::uint8_t i = 1; i + 1 < n; ++i) {
    delta[i] = wrap_angle(leg_dir[i] - leg_dir[i - 1]);
    if (std::fabs(delta[i]) > kMaxCornerAngle) return PathStatus::kCornerTooSharp;
    if (std::fabs(delta[i]) < R(1e-6)) continue;  // collinear: no turn
    turn[i] = plan_turn(delta[i], spec.turn_radius, spec.ramp_length);
    if (std::fabs(turn[i].kappa) * top_speed(spec.law) > lim.yaw_rate_max) {
      return PathStatus::kTurnRateAboveBox;
    }
    turn_setback(turn[i], delta[i], &d_in[i], &d_out[i]);
  }
  std::array<real_t, kMaxWaypoints> straight{};
  for (std::uint8_t i = 0; i + 1 < n; ++i) {
    straight[i] = leg_len[i] - d_out[i] - d_in[i + 1];  // d_out[0] = d_in[n-1] = 0
    if (straight[i] < R(0)) return PathStatus::kLegTooShort;
  }
  ReferencePath p;
  p.kind = PathKind::kRoute;
  RoutePath& r = p.route;
  r.law = spec.law;
  r.depth = spec.depth;
  real_t x = spec.x[0], y = spec.y[0], psi = leg_dir[0];
  for (std::uint8_t i = 0; i + 1 < n; ++i) {
    // The first and last legs always get a line (possibly of length 0 would break the
    // extrapolation), so they are kept even when short; inner empty lines are skipped.
    const bool end_leg = (i == 0) || (i + 2 == n);
    if (straight[i] > R(0) || end_leg) {
      if (!append(&r, straight[i] > R(0) ? straight[i] : R(1e-3), R(0), R(0), x, y, psi)) {
        return PathStatus::kTooManyWaypoints;
      }
      position(r.segment[r.count - 1], r.segment[r.count - 1].length, &x, &y);
    }
    if (i + 2 == n) break;
    const std::uint8_t c = static_cast<std::uint8_t>(i + 1);
    if (std::fabs(delta[c]) < R(1e-6)) continue;
    const Turn& t = turn[c];
    const real_t len[3] = {t.ramp, t.arc, t.ramp};
    const real_t k0[3] = {R(0), t.kappa, t.kappa};
    const real_t k1[3] = {t.kappa, t.kappa, R(0)};
    for (int k = 0; k < 3; ++k) {
      if (!(len[k] > R(0))) continue;
      if (!append(&r, len[k], k0[k], k1[k], x, y, psi)) return PathStatus::kTooManyWaypoints;
      const PathSegment& g = r.segment[r.count - 1];
      position(g, g.length, &x, &y);
      psi = curve(g, g.length).psi;
    }
  }
  st = validate(p, lim);
  if (st != PathStatus::kOk) return st;
  *out = p;
  return PathStatus::kOk;
}

real_t max_curvature(const RoutePath& r) {
  real_t k = R(0);
  for (std::uint8_t i = 0; i < r.count && i < kMaxPathSegments; ++i) {
    k = std::fmax(k, std::fmax(std::fabs(r.segment[i].k0), std::fabs(r.segment[i].k1)));
  }
  return k;
}

PathStatus validate(const ReferencePath& p, const PathLimits& lim) {
  if (p.kind == PathKind::kHelix) {
    return validate(p.helix) == Status::kOk ? PathStatus::kOk : PathStatus::kBadHelix;
  }
  if (p.kind != PathKind::kRoute) return PathStatus::kUnknownKind;
  const RoutePath& r = p.route;
  if (r.count < 1) return PathStatus::kTooFewWaypoints;
  if (r.count > kMaxPathSegments) return PathStatus::kTooManyWaypoints;
  real_t s = R(0);
  for (std::uint8_t i = 0; i < r.count; ++i) {
    const PathSegment& g = r.segment[i];
    if (!finite(g.s0) || !finite(g.length) || !finite(g.x0) || !finite(g.y0) || !finite(g.psi0) ||
        !finite(g.k0) || !finite(g.k1)) {
      return PathStatus::kNonFinite;
    }
    if (!(g.length > R(0))) return PathStatus::kBadTurnGeometry;
    if (std::fabs(g.s0 - s) > R(1e-3) * (R(1) + s)) return PathStatus::kBadTurnGeometry;
    s = g.s0 + g.length;
  }
  // The route is extrapolated along its first and last segments: they must be lines.
  const PathSegment& first = r.segment[0];
  const PathSegment& last = r.segment[r.count - 1];
  if (first.k0 != R(0) || first.k1 != R(0) || last.k0 != R(0) || last.k1 != R(0)) {
    return PathStatus::kBadTurnGeometry;
  }
  PathStatus st = check_law(r.law, lim);
  if (st != PathStatus::kOk) return st;
  if (max_curvature(r) * top_speed(r.law) > lim.yaw_rate_max) {
    return PathStatus::kTurnRateAboveBox;
  }
  return check_depth(r.depth, top_speed(r.law), lim);
}

PathProgress progress(const TimeLaw& law, real_t t) {
  PathProgress p;
  const real_t v0 = law.start_speed, dv = law.cruise_speed - law.start_speed, T = law.ramp_time;
  if (t <= R(0) || !(T > R(0))) {
    const real_t v = (t <= R(0)) ? v0 : law.cruise_speed;
    p.s = v * t;
    p.s_dot = v;
    p.s_ddot = R(0);
  } else if (t < T) {
    const real_t u = t / T;
    p.s = v0 * t + dv * T * smooth_int(u);
    p.s_dot = v0 + dv * smooth(u);
    p.s_ddot = dv * smooth_d(u) / T;
  } else {
    p.s = v0 * T + dv * T * R(0.5) + law.cruise_speed * (t - T);
    p.s_dot = law.cruise_speed;
    p.s_ddot = R(0);
  }
  return p;
}

ReferenceSample reference_at(const ReferencePath& p, real_t t) {
  if (p.kind == PathKind::kHelix) return helix_reference(p.helix, t);
  const RoutePath& r = p.route;
  const PathProgress q = progress(r.law, t);
  // The segment holding s: the last one starting at or before it (the first before s = 0).
  std::uint8_t k = 0;
  const std::uint8_t n = r.count < kMaxPathSegments ? r.count : kMaxPathSegments;
  for (std::uint8_t i = 1; i < n; ++i) {
    if (r.segment[i].s0 <= q.s) k = i;
  }
  const PathSegment& g = r.segment[k];
  const real_t w = q.s - g.s0;
  const LocalCurve c = curve(g, w);
  real_t x = R(0), y = R(0);
  position(g, w, &x, &y);
  const DepthSample d = depth_at(r.depth, q.s);

  const real_t cp = std::cos(c.psi), sp = std::sin(c.psi);
  const real_t v = q.s_dot, a = q.s_ddot, v2 = v * v;
  // theta = atan(g), g = -z_s:  theta' = g' / (1 + g^2),
  // theta'' = g'' / (1 + g^2) - 2 g g'^2 / (1 + g^2)^2.
  const real_t gz = -d.z_s, gz_d = -d.z_ss * v, gz_dd = -d.z_sss * v2 - d.z_ss * a;
  const real_t den = R(1) + gz * gz;
  ReferenceSample s;
  s.eta << x, y, d.z, std::atan(gz), wrap_angle(c.psi);
  s.eta_dot << cp * v, sp * v, d.z_s * v, gz_d / den, c.kappa * v;
  s.eta_ddot << -sp * c.kappa * v2 + cp * a, cp * c.kappa * v2 + sp * a, d.z_ss * v2 + d.z_s * a,
      gz_dd / den - R(2) * gz * gz_d * gz_d / (den * den), c.kappa_s * v2 + c.kappa * a;
  return s;
}

}  // namespace auv
