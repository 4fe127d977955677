// Reference paths (firmware/reference/path.hpp): continuity at every segment join, limits the
// path promises, analytic derivatives against central differences, and each refusal reason.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "firmware/core/math.hpp"
#include "firmware/reference/path.hpp"

using namespace auv;

namespace {

const double kEps = std::numeric_limits<real_t>::epsilon();
const bool kDouble = sizeof(real_t) == 8;

// The paper fleet's box (nu_max = 2, 1.2, 0.7 m/s, 0.1, 0.3 rad/s; theta_max 0.5) at the 0.8
// share a path may use.
PathLimits paper_limits() {
  PathLimits l;
  l.speed_max = R(1.6);
  l.yaw_rate_max = R(0.24);
  l.pitch_rate_max = R(0.08);
  l.pitch_max = R(0.4);
  l.accel_max = R(0.2);
  l.z_min = R(-100);
  l.z_max = R(20);
  return l;
}

// A route with a 90 deg left, a 45 deg right and a 121 deg left corner, a speed ramp and a
// dive and climb.
RouteSpec test_route() {
  RouteSpec r;
  const double wx[] = {0, 120, 120, 200, 120};
  const double wy[] = {0, 0, 100, 180, 200};
  r.count = 5;
  for (int i = 0; i < 5; ++i) {
    r.x[i] = static_cast<real_t>(wx[i]);
    r.y[i] = static_cast<real_t>(wy[i]);
  }
  r.turn_radius = R(8);
  r.ramp_length = R(6);
  r.law.cruise_speed = R(1.2);
  r.law.start_speed = R(0.5);
  r.law.ramp_time = R(20);
  r.depth.count = 3;
  r.depth.s = {R(0), R(100), R(300)};
  r.depth.z = {R(-6), R(-12), R(-8)};
  return r;
}

ReferencePath built(const RouteSpec& r) {
  ReferencePath p;
  REQUIRE(build_route(r, paper_limits(), &p) == PathStatus::kOk);
  return p;
}

// Bounds of the path's derivatives with respect to arc length, from its parameters: the
// smoothstep ramp has max |S'| = 1.875, |S''| = 10/sqrt(3), |S'''| = 60.
struct Bounds {
  double kappa, kappa_s, kappa_ss, z_s, z_ss, z_sss;
};
Bounds bounds(const RouteSpec& r) {
  Bounds b{};
  const double k = 1.0 / static_cast<double>(r.turn_radius), L = static_cast<double>(r.ramp_length);
  b.kappa = k;
  b.kappa_s = 1.875 * k / L;
  b.kappa_ss = 5.7735 * k / (L * L);
  for (int i = 0; i + 1 < r.depth.count; ++i) {
    const double ds = static_cast<double>(r.depth.s[i + 1] - r.depth.s[i]);
    const double dz = std::fabs(static_cast<double>(r.depth.z[i + 1] - r.depth.z[i]));
    b.z_s = std::fmax(b.z_s, 1.875 * dz / ds);
    b.z_ss = std::fmax(b.z_ss, 5.7735 * dz / (ds * ds));
    b.z_sss = std::fmax(b.z_sss, 60 * dz / (ds * ds * ds));
  }
  return b;
}

// Third time derivative bound of every component at speed v, acceleration a (|s'''| <= j):
//   x''' = -(kappa_s v^3 + 3 kappa v a) sin psi - kappa^2 v^3 cos psi + s''' cos psi,
//   psi''' = kappa_ss v^3 + 3 kappa_s v a + kappa s''', z''' likewise with z_s,
// theta = atan(-z_s): bounded by the same terms plus products of z_ss (|z_s| < 1).
double jerk_bound(const Bounds& b, double v, double a, double j) {
  const double v3 = v * v * v;
  const double horiz = b.kappa_s * v3 + 3 * b.kappa * v * a + b.kappa * b.kappa * v3 + j;
  const double yaw = b.kappa_ss * v3 + 3 * b.kappa_s * v * a + b.kappa * j;
  const double depth = b.z_sss * v3 + 3 * b.z_ss * v * a + b.z_s * j;
  const double pitch = depth + 6 * b.z_ss * b.z_ss * b.z_s * v3 + 2 * b.z_ss * b.z_ss * v * a;
  return std::fmax(std::fmax(horiz, yaw), std::fmax(depth, pitch));
}

double max_abs(const Vec5& v) {
  return static_cast<double>(v.cwiseAbs().maxCoeff());
}

// t at which the time law reaches arc length s (bisection; s(t) is increasing).
double time_of(const TimeLaw& law, double s) {
  double lo = 0, hi = 1e5;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (static_cast<double>(progress(law, static_cast<real_t>(mid)).s) < s ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST_CASE("path: the helix path is helix_reference() exactly") {
  const ReferencePath p = helix_path(helix_params_paper());
  REQUIRE(validate(p, paper_limits()) == PathStatus::kOk);
  for (double t = 0; t < 300; t += 11.1) {
    const ReferenceSample a = reference_at(p, static_cast<real_t>(t));
    const ReferenceSample b = helix_reference(p.helix, static_cast<real_t>(t));
    REQUIRE(a.eta == b.eta);
    REQUIRE(a.eta_dot == b.eta_dot);
    REQUIRE(a.eta_ddot == b.eta_ddot);
  }
}

TEST_CASE("path: position, velocity and acceleration are continuous across every join") {
  const RouteSpec spec = test_route();
  const ReferencePath p = built(spec);
  const RoutePath& r = p.route;
  REQUIRE(r.count >= 10);
  const Bounds b = bounds(spec);
  const double v = static_cast<double>(spec.law.cruise_speed);
  const double a_max = 1.875 * (v - static_cast<double>(spec.law.start_speed)) /
                       static_cast<double>(spec.law.ramp_time);
  const double j_max = 5.7735 * (v - static_cast<double>(spec.law.start_speed)) /
                       std::pow(static_cast<double>(spec.law.ramp_time), 2);
  const double J = jerk_bound(b, v, a_max, j_max);
  // Across a join at t: |f(t + d) - f(t - d)| <= 2 d max|f'| (+ rounding of the values).
  const double d = kDouble ? 1e-4 : 2e-2;
  for (std::uint8_t i = 1; i < r.count; ++i) {
    const double tj = time_of(r.law, static_cast<double>(r.segment[i].s0));
    const ReferenceSample m = reference_at(p, static_cast<real_t>(tj - d));
    const ReferenceSample q = reference_at(p, static_cast<real_t>(tj + d));
    Vec5 de = q.eta - m.eta;
    de[kPsi] = wrap_angle(de[kPsi]);
    const double round = 16 * kEps * 400;  // values up to ~400 m
    CAPTURE(i, tj);
    REQUIRE(max_abs(de) <= 2 * d * 1.6 + round);
    REQUIRE(max_abs(q.eta_dot - m.eta_dot) <= 2 * d * 1.0 + 16 * kEps * 10);
    REQUIRE(max_abs(q.eta_ddot - m.eta_ddot) <= 2 * d * J + 64 * kEps);
  }
}

TEST_CASE("path: a bare line-arc join would jump in acceleration by v^2 / R (the check bites)") {
  RouteSpec spec = test_route();
  spec.ramp_length = R(0);
  spec.depth.count = 1;
  spec.law.start_speed = spec.law.cruise_speed;
  spec.law.ramp_time = R(0);
  const ReferencePath p = built(spec);
  const double t0 = time_of(p.route.law, static_cast<double>(p.route.segment[1].s0));
  const ReferenceSample m = reference_at(p, static_cast<real_t>(t0 - 1e-3));
  const ReferenceSample q = reference_at(p, static_cast<real_t>(t0 + 1e-3));
  const double v = 1.2, jump = v * v / 8;  // centripetal acceleration of the 8 m arc
  const double dx = static_cast<double>(q.eta_ddot[kX] - m.eta_ddot[kX]);
  const double dy = static_cast<double>(q.eta_ddot[kY] - m.eta_ddot[kY]);
  REQUIRE(std::hypot(dx, dy) == Approx(jump).epsilon(0.01));
}

TEST_CASE("path: turn rate, speed and pitch stay inside the limits the path promises") {
  const ReferencePath p = built(test_route());
  const PathLimits l = paper_limits();
  const double end = static_cast<double>(p.route.length) / 1.2 + 60;
  double max_yaw_rate = 0;
  for (double t = 0; t < end; t += 0.25) {
    const ReferenceSample s = reference_at(p, static_cast<real_t>(t));
    const double speed = static_cast<double>(s.eta_dot.head<3>().norm());
    REQUIRE(speed <= static_cast<double>(l.speed_max));
    REQUIRE(std::fabs(static_cast<double>(s.eta_dot[kPsi])) <=
            static_cast<double>(l.yaw_rate_max) * (1 + 1e-5));
    REQUIRE(std::fabs(static_cast<double>(s.eta[kTheta])) <= static_cast<double>(l.pitch_max));
    REQUIRE(std::fabs(static_cast<double>(s.eta_dot[kTheta])) <=
            static_cast<double>(l.pitch_rate_max));
    max_yaw_rate = std::fmax(max_yaw_rate, std::fabs(static_cast<double>(s.eta_dot[kPsi])));
  }
  // The arcs are flown: the turn rate reaches v / R = 1.2 / 8.
  REQUIRE(max_yaw_rate == Approx(1.2 / 8).epsilon(1e-3));
}

TEST_CASE("path: the route ends on its last waypoint and follows its legs") {
  const RouteSpec spec = test_route();
  const ReferencePath p = built(spec);
  const RoutePath& r = p.route;
  const PathSegment& last = r.segment[r.count - 1];
  const double ex = static_cast<double>(last.x0) +
                    static_cast<double>(last.length) * std::cos(static_cast<double>(last.psi0));
  const double ey = static_cast<double>(last.y0) +
                    static_cast<double>(last.length) * std::sin(static_cast<double>(last.psi0));
  const double tol = kDouble ? 1e-6 : 1e-2;
  REQUIRE(ex == Approx(120).margin(tol));
  REQUIRE(ey == Approx(200).margin(tol));
  // The last leg's heading is the direction from waypoint 3 to waypoint 4.
  REQUIRE(static_cast<double>(wrap_angle(last.psi0)) ==
          Approx(std::atan2(20.0, -80.0)).margin(kDouble ? 1e-9 : 1e-4));
}

TEST_CASE("path: analytic derivatives match central finite differences") {
  const RouteSpec spec = test_route();
  const ReferencePath p = built(spec);
  const Bounds b = bounds(spec);
  // Central difference error: h^2 / 6 max|f'''| (truncation) + eps |f| / h (rounding).
  // f = eta: f''' is the jerk bound J; f = eta_dot: f''' is the 4th derivative, bounded by
  // J times the largest rate factor (v kappa_ss / kappa_s, v z_sss / z_ss, 1 / ramp time) = J K.
  const double h = kDouble ? 1e-3 : 0.05;
  const double v = 1.2, a = 1.875 * 0.7 / 20, j = 5.7735 * 0.7 / 400;
  const double J = jerk_bound(b, v, a, j);
  const double K = std::fmax(std::fmax(v * b.kappa_ss / b.kappa_s, v * b.z_sss / b.z_ss), 1.0);
  const double tol1 = h * h / 6 * J + 4 * kEps * 400 / h;
  const double tol2 = h * h / 6 * J * K * 4 + 4 * kEps * 10 / h;
  const double end = static_cast<double>(p.route.length) / 1.2 + 30;
  for (double t = 0.37; t < end; t += 1.93) {
    const ReferenceSample m = reference_at(p, static_cast<real_t>(t - h));
    const ReferenceSample c = reference_at(p, static_cast<real_t>(t));
    const ReferenceSample q = reference_at(p, static_cast<real_t>(t + h));
    Vec5 d = q.eta - m.eta;
    d[kPsi] = wrap_angle(d[kPsi]);
    CAPTURE(t);
    REQUIRE(max_abs(d / static_cast<real_t>(2 * h) - c.eta_dot) <= tol1);
    REQUIRE(max_abs((q.eta_dot - m.eta_dot) / static_cast<real_t>(2 * h) - c.eta_ddot) <= tol2);
  }
}

TEST_CASE("path: the time law ramps smoothly to the cruise speed") {
  TimeLaw law;
  law.start_speed = R(0.4);
  law.cruise_speed = R(1.4);
  law.ramp_time = R(30);
  const PathProgress a = progress(law, R(0));
  const PathProgress e = progress(law, R(30));
  REQUIRE(static_cast<double>(a.s_dot) == Approx(0.4));
  REQUIRE(static_cast<double>(e.s_dot) == Approx(1.4));
  // s(T) = v0 T + (v1 - v0) T / 2 and the continuation is seamless.
  REQUIRE(static_cast<double>(e.s) == Approx(0.4 * 30 + 0.5 * 30).epsilon(10 * kEps));
  const double peak = static_cast<double>(progress(law, R(15)).s_ddot);
  REQUIRE(peak == Approx(1.875 * 1.0 / 30).epsilon(10 * kEps));
}

TEST_CASE("path: a lawnmower survey alternates its lines and turns on the chosen side") {
  LawnmowerSpec l;
  l.line_length = R(150);
  l.line_spacing = R(40);
  l.line_count = 4;
  RouteSpec r;
  REQUIRE(lawnmower_waypoints(l, &r) == PathStatus::kOk);
  REQUIRE(r.count == 8);
  REQUIRE(static_cast<double>(r.x[1]) == Approx(150));
  REQUIRE(static_cast<double>(r.x[2]) == Approx(150));
  REQUIRE(static_cast<double>(r.y[2]) == Approx(40));
  REQUIRE(static_cast<double>(r.x[3]) == Approx(0).margin(1e-9));
  r.turn_radius = R(15);
  r.law.cruise_speed = R(1);
  r.law.start_speed = R(1);
  r.depth.z[0] = R(-8);
  ReferencePath p;
  REQUIRE(build_route(r, paper_limits(), &p) == PathStatus::kOk);
  // First turn left: the heading rises through pi/2 to pi.
  const ReferenceSample s = reference_at(p, R(200));
  REQUIRE(std::cos(static_cast<double>(s.eta[kPsi])) == Approx(-1).margin(1e-6));
  l.line_count = static_cast<std::uint8_t>(kMaxWaypoints / 2 + 1);
  REQUIRE(lawnmower_waypoints(l, &r) == PathStatus::kTooManyWaypoints);
  l.line_count = 4;
  l.line_spacing = R(0);
  REQUIRE(lawnmower_waypoints(l, &r) == PathStatus::kBadTurnGeometry);
}

TEST_CASE("path: a route the fleet cannot fly is refused with its reason") {
  const PathLimits lim = paper_limits();
  ReferencePath out = helix_path(helix_params_paper());
  auto reason = [&](const RouteSpec& r) { return build_route(r, lim, &out); };
  RouteSpec r = test_route();
  REQUIRE(reason(r) == PathStatus::kOk);

  RouteSpec bad = r;  // a near reversal at waypoint 2
  bad.x[2] = R(0.5);
  bad.y[2] = R(1);
  REQUIRE(reason(bad) == PathStatus::kCornerTooSharp);
  bad = r;  // 1.2 m/s on a 4 m turn = 0.3 rad/s > 0.24
  bad.turn_radius = R(4);
  REQUIRE(reason(bad) == PathStatus::kTurnRateAboveBox);
  bad = r;  // the 121 deg corner's turn (setback ~ 60 tan 60.5 deg) does not fit on its 82 m leg
  bad.turn_radius = R(60);
  bad.law.cruise_speed = R(1);
  REQUIRE(reason(bad) == PathStatus::kLegTooShort);
  bad = r;
  bad.law.cruise_speed = R(1.7);
  REQUIRE(reason(bad) == PathStatus::kSpeedAboveBox);
  bad = r;
  bad.law.cruise_speed = R(0);
  REQUIRE(reason(bad) == PathStatus::kSpeedTooLow);
  bad = r;
  bad.law.ramp_time = R(2);  // 1.875 * 0.7 / 2 = 0.66 m/s^2 > 0.2
  REQUIRE(reason(bad) == PathStatus::kAccelerationAboveLimit);
  bad = r;
  bad.x[3] = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(reason(bad) == PathStatus::kNonFinite);
  bad = r;
  bad.y[1] = std::numeric_limits<real_t>::infinity();
  REQUIRE(reason(bad) == PathStatus::kNonFinite);
  bad = r;
  bad.count = static_cast<std::uint8_t>(kMaxWaypoints + 1);
  REQUIRE(reason(bad) == PathStatus::kTooManyWaypoints);
  bad = r;
  bad.count = 1;
  REQUIRE(reason(bad) == PathStatus::kTooFewWaypoints);
  bad = r;
  bad.x[2] = bad.x[1];
  bad.y[2] = bad.y[1];
  REQUIRE(reason(bad) == PathStatus::kCoincidentWaypoints);
  bad = r;
  bad.turn_radius = R(-1);
  REQUIRE(reason(bad) == PathStatus::kBadTurnGeometry);
  bad = r;
  bad.depth.z[1] = R(-150);
  REQUIRE(reason(bad) == PathStatus::kDepthOutsideBox);
  bad = r;  // 40 m of depth over 60 m of track: atan(1.875 * 40 / 60) > 0.4 rad
  bad.depth.s[1] = R(60);
  bad.depth.z[1] = R(-46);
  REQUIRE(reason(bad) == PathStatus::kClimbAboveBox);
  bad = r;
  bad.depth.s[1] = R(0);
  REQUIRE(reason(bad) == PathStatus::kBadDepthProfile);
  bad = r;  // two knots at one depth 1e-30 m apart: no slope, but 0 / (ds * ds) in the pitch rate
  bad.depth.count = 2;
  bad.depth.s[1] = R(1e-30);
  bad.depth.z[1] = bad.depth.z[0];
  REQUIRE(reason(bad) == PathStatus::kBadDepthProfile);
  // A refused route leaves the output untouched.
  REQUIRE(out.kind == PathKind::kRoute);
  ReferencePath keep = helix_path(helix_params_paper());
  REQUIRE(build_route(bad, lim, &keep) == PathStatus::kBadDepthProfile);
  REQUIRE(keep.kind == PathKind::kHelix);
  // A corrupted compiled route is caught by validate().
  ReferencePath c = built(r);
  c.route.segment[3].k0 = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(validate(c, lim) == PathStatus::kNonFinite);
  c = built(r);
  c.route.law.cruise_speed = R(3);
  REQUIRE(validate(c, lim) == PathStatus::kSpeedAboveBox);
}

TEST_CASE("path: a speed ramp that slows down is checked at its start speed") {
  // The law ramps from start_speed to cruise_speed; a ramp that slows down flies its start
  // speed first, so the turn-rate, 3-D speed and pitch-rate checks must hold at the faster end.
  const PathLimits lim = paper_limits();
  ReferencePath out;
  RouteSpec r = test_route();
  r.depth.count = 1;  // level, so only the turns matter
  r.turn_radius = R(6);
  r.law.cruise_speed = R(1.2);  // 1.2 / 6 = 0.2 rad/s, inside 0.24
  r.law.ramp_time = R(200);     // the first corner (near 110 m) is flown at about 1.55 m/s
  r.law.start_speed = R(1.4);   // 1.4 / 6 = 0.233 rad/s
  REQUIRE(build_route(r, lim, &out) == PathStatus::kOk);
  double peak = 0;
  for (double t = 0; t < 200; t += 0.25) {
    peak = std::fmax(
        peak,
        std::fabs(static_cast<double>(reference_at(out, static_cast<real_t>(t)).eta_dot[kPsi])));
  }
  REQUIRE(peak <= static_cast<double>(lim.yaw_rate_max));
  REQUIRE(peak > 1.3 / 6);     // the corner is flown while still fast
  r.law.start_speed = R(1.6);  // 1.6 / 6 = 0.267 rad/s > 0.24
  REQUIRE(build_route(r, lim, &out) == PathStatus::kTurnRateAboveBox);

  RouteSpec d = test_route();  // a 1 m dive over the first 10 m of track
  d.law.ramp_time = R(40);
  d.depth.count = 2;
  d.depth.s = {R(0), R(10)};
  d.depth.z = {R(-6), R(-7)};
  // Pitch rate 5.77 x 1 / 10^2 x v: 0.069 rad/s at 1.2 m/s, 0.089 > 0.08 at 1.55 m/s.
  d.law.start_speed = R(1.55);
  REQUIRE(build_route(d, lim, &out) == PathStatus::kClimbAboveBox);
  // 3-D speed: 1.6 m/s along a slope of 1.875 x 1 / 10 is above 1.6 m/s.
  d.depth.s[1] = R(100);
  d.law.start_speed = R(1.6);
  REQUIRE(build_route(d, lim, &out) == PathStatus::kSpeedAboveBox);
  d.law.start_speed = R(1.2);
  REQUIRE(build_route(d, lim, &out) == PathStatus::kOk);
}
