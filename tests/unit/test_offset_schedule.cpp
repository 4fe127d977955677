// Formation changes in flight (firmware/formation/offset_schedule.hpp): the quintic blend's
// duration from the bounds, its continuity, its derivatives and the schedule's checks.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "firmware/formation/offset_schedule.hpp"

using namespace auv;

namespace {

const bool kDouble = sizeof(real_t) == 8;

Vec5 v5(double x, double y, double z = 0) {
  Vec5 v = Vec5::Zero();
  v << static_cast<real_t>(x), static_cast<real_t>(y), static_cast<real_t>(z), R(0), R(0);
  return v;
}

// One change at t = 50 from d0 = (8, 0, 0) to (0, 12, 0) with the shortest allowed blend.
struct Fixture {
  OffsetBounds b{R(0.3), R(0.05)};
  Vec5 d0 = v5(8, 0);
  std::array<Vec5, kMaxNeighbours> rel0{};
  OffsetSchedule s;
  Fixture() {
    rel0[0] = v5(8, -8);
    s.count = 1;
    s.change[0].start = R(50);
    s.change[0].offset = v5(0, 12);
    s.change[0].relative[0] = v5(-8, 4);
    // The shortest blend both the own change and the relative one allow (the latter moves at
    // up to twice the bounds: both ends move).
    s.change[0].duration =
        std::fmax(blend_duration(s.change[0].offset - d0, b),
                  blend_duration(s.change[0].relative[0] - rel0[0], {R(0.6), R(0.1)}));
  }
};

}  // namespace

TEST_CASE("offsets: the blend duration is the shorter of the two bounds' limits") {
  const OffsetBounds b{R(0.3), R(0.05)};
  // |D| = 10: speed needs 1.875 * 10 / 0.3 = 62.5 s, acceleration sqrt(5.7735 * 10 / 0.05) = 34 s.
  REQUIRE(static_cast<double>(blend_duration(v5(6, 8), b)) == Approx(62.5).epsilon(1e-6));
  // |D| = 0.1: acceleration dominates, sqrt(5.7735 * 0.1 / 0.05) = 3.398 s.
  REQUIRE(static_cast<double>(blend_duration(v5(0.1, 0), b)) ==
          Approx(std::sqrt(5.773502691896258 * 2)).epsilon(1e-6));
}

TEST_CASE("offsets: the blend keeps offset velocity and acceleration inside the bounds") {
  Fixture f;
  REQUIRE(validate(f.s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kOk);
  const double T = static_cast<double>(f.s.change[0].duration);
  double vmax = 0, amax = 0;
  for (double t = 0; t < 60 + T; t += 0.05) {
    const OffsetSample o = offset_at(f.s, f.d0, static_cast<real_t>(t));
    vmax = std::fmax(vmax, static_cast<double>(o.d_dot.head<3>().norm()));
    amax = std::fmax(amax, static_cast<double>(o.d_ddot.head<3>().norm()));
  }
  REQUIRE(vmax <= 0.3 * (1 + 1e-5));
  REQUIRE(amax <= 0.05 * (1 + 1e-5));
  // Ends exactly on the new offset, starts exactly on the old one.
  REQUIRE(offset_at(f.s, f.d0, R(49.9)).d == f.d0);
  REQUIRE(offset_at(f.s, f.d0, static_cast<real_t>(50 + T + 0.1)).d == f.s.change[0].offset);
  REQUIRE(relative_at(f.s, f.rel0[0], 0, static_cast<real_t>(50 + T + 0.1)) ==
          f.s.change[0].relative[0]);
}

TEST_CASE("offsets: continuous at both ends, derivatives match central differences") {
  Fixture f;
  const double T = static_cast<double>(f.s.change[0].duration);
  // Across the ends: S' = S'' = 0 there, so d, d', d'' change by at most 2 e max|next derivative|
  // (the jerk bound 60 |D| / T^3 for d'').
  const double D = 12.0 * std::sqrt(1 + 64.0 / 144), e = kDouble ? 1e-5 : 1e-2;
  for (double tj : {50.0, 50 + T}) {
    const OffsetSample m = offset_at(f.s, f.d0, static_cast<real_t>(tj - e));
    const OffsetSample q = offset_at(f.s, f.d0, static_cast<real_t>(tj + e));
    const double round = kDouble ? 1e-12 : 1e-4;
    REQUIRE(static_cast<double>((q.d - m.d).norm()) <= 2 * e * 0.3 + round);
    REQUIRE(static_cast<double>((q.d_dot - m.d_dot).norm()) <= 2 * e * 0.05 + round);
    REQUIRE(static_cast<double>((q.d_ddot - m.d_ddot).norm()) <=
            2 * e * 60 * D / (T * T * T) + round);
  }
  // Central differences: error <= h^2 / 6 max|f'''| + 2 eps |f| / h; f''' of d is the jerk
  // (<= 60 |D| / T^3), of d' the snap (<= 360 |D| / T^4 bounds |S''''| = 360 |1 - 2u|).
  const double h = kDouble ? 1e-3 : 0.2;
  const double eps = std::numeric_limits<real_t>::epsilon();
  const double tol1 = h * h / 6 * 60 * D / std::pow(T, 3) + 4 * eps * 20 / h;
  const double tol2 = h * h / 6 * 360 * D / std::pow(T, 4) + 4 * eps * 1 / h;
  for (double t = 50.3; t < 50 + T; t += 1.7) {
    const OffsetSample m = offset_at(f.s, f.d0, static_cast<real_t>(t - h));
    const OffsetSample c = offset_at(f.s, f.d0, static_cast<real_t>(t));
    const OffsetSample q = offset_at(f.s, f.d0, static_cast<real_t>(t + h));
    REQUIRE(static_cast<double>(((q.d - m.d) / static_cast<real_t>(2 * h) - c.d_dot).norm()) <=
            tol1);
    REQUIRE(static_cast<double>(
                ((q.d_dot - m.d_dot) / static_cast<real_t>(2 * h) - c.d_ddot).norm()) <= tol2);
  }
}

TEST_CASE("offsets: a schedule the fleet cannot follow is refused with its reason") {
  Fixture f;
  OffsetSchedule s = f.s;
  s.change[0].duration = f.s.change[0].duration * R(0.9);  // faster than the bounds allow
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kTooFast);
  s = f.s;
  s.change[0].offset[kX] = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kNonFinite);
  s = f.s;
  s.change[0].start = R(-1);
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kOverlap);
  s = f.s;  // a second change starting before the first has ended
  s.count = 2;
  s.change[1] = s.change[0];
  s.change[1].start = s.change[0].start + s.change[0].duration * R(0.5);
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kOverlap);
  s.count = static_cast<std::uint8_t>(kMaxFormationChanges + 1);
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kTooManyChanges);
  REQUIRE(validate(f.s, f.d0, f.rel0, 1, OffsetBounds{R(0), R(1)}) == ScheduleStatus::kBadBounds);
  // The relative offset's change is checked too: a neighbour moving twice as far as allowed.
  s = f.s;
  s.change[0].relative[0] = f.rel0[0] + R(3) * (f.s.change[0].relative[0] - f.rel0[0]);
  REQUIRE(validate(s, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kTooFast);
  OffsetSchedule none;
  REQUIRE(validate(none, f.d0, f.rel0, 1, f.b) == ScheduleStatus::kOk);
  REQUIRE(offset_at(none, f.d0, R(100)).d == f.d0);
}
