// Heading and angle errors wrap at +-pi, so a vehicle at psi = pi - 0.01 tracking psi_r = -pi +
// 0.01 sees an error of -0.02 rad, not 2 pi - 0.02.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "firmware/core/math.hpp"

using namespace auv;

TEST_CASE("wrap_angle maps every angle into -pi..pi and keeps its class mod 2 pi") {
  const double eps = sizeof(real_t) == 8 ? 1e-12 : 2e-5;
  for (double a = -50.0; a <= 50.0; a += 0.37) {
    const double w = static_cast<double>(wrap_angle(static_cast<real_t>(a)));
    REQUIRE(w >= -M_PI - eps);
    REQUIRE(w < M_PI + eps);
    const double k = (a - w) / (2 * M_PI);
    REQUIRE(std::fabs(k - std::round(k)) < eps * 50);
  }
}

TEST_CASE("pose_error wraps theta and psi across the +-pi seam, not positions") {
  Vec5 eta, ref;
  eta << R(100), R(0), R(0), R(0.1), static_cast<real_t>(M_PI - 0.01);
  ref << R(-100), R(0), R(0), R(0.1), static_cast<real_t>(-M_PI + 0.01);
  const Vec5 e = pose_error(eta, ref);
  const double tol = sizeof(real_t) == 8 ? 1e-12 : 1e-5;
  REQUIRE(static_cast<double>(e[kX]) == Approx(200.0));
  REQUIRE(static_cast<double>(e[kPsi]) == Approx(-0.02).margin(tol));
  eta[kPsi] = static_cast<real_t>(-M_PI + 0.01);
  ref[kPsi] = static_cast<real_t>(M_PI - 0.01);
  REQUIRE(static_cast<double>(pose_error(eta, ref)[kPsi]) == Approx(0.02).margin(tol));
}

TEST_CASE("signed_pow is finite at zero and odd-symmetric") {
  REQUIRE(signed_pow(R(0), R(0.5)) == R(0));
  REQUIRE(signed_pow(R(0), R(0)) == R(0));
  REQUIRE(static_cast<double>(signed_pow(R(-4), R(0.5))) == Approx(-2.0));
  REQUIRE(static_cast<double>(signed_pow(R(4), R(0.5))) == Approx(2.0));
  const real_t tiny = std::numeric_limits<real_t>::denorm_min();
  REQUIRE(std::isfinite(signed_pow(tiny, R(0.25))));
  REQUIRE(std::isfinite(signed_pow(-tiny, R(0.25))));
}
