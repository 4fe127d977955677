// The helix reference (27): analytic derivatives against finite differences.
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/core/math.hpp"
#include "firmware/reference/helix.hpp"

using namespace auv;

TEST_CASE("helix position matches (27) and the angles follow the tangent") {
  const HelixParams p = helix_params_paper();
  for (double t = 0; t <= 300; t += 7.5) {
    const ReferenceSample r = helix_reference(p, static_cast<real_t>(t));
    const double w = M_PI / 200;
    const double eps = sizeof(real_t) == 8 ? 1e-9 : 1e-3;
    REQUIRE(static_cast<double>(r.eta[0]) == Approx(35 * std::cos(w * t)).margin(eps * 35));
    REQUIRE(static_cast<double>(r.eta[1]) == Approx(35 * std::sin(w * t)).margin(eps * 35));
    REQUIRE(static_cast<double>(r.eta[2]) == Approx(-0.06 * t - 6).margin(eps * 30));
    // Constant-pitch helix: theta_r = atan(0.06 / (35 pi/200)) for all t.
    REQUIRE(static_cast<double>(r.eta[3]) == Approx(std::atan2(0.06, 35 * w)).margin(eps));
    // psi_r is the tangent's heading: psi_r' = w.
    REQUIRE(static_cast<double>(r.eta_dot[4]) == Approx(w).margin(eps));
  }
}

TEST_CASE("helix derivatives match central finite differences") {
  // Central differences have truncation error |f'''| dt^2 / 6; with dt = 1e-3 s and
  // |f'''| <= a w^3 = 35 (pi/200)^3 ~ 1.4e-4 that is ~2e-11, far below the rounding
  // error ~ eps |f| / dt, which sets the tolerance (double: ~1e-11 for eta_dot). Float builds
  // need a larger dt (rounding ~ 6e-8 * 35 / dt).
  const bool dbl = sizeof(real_t) == 8;
  const double dt = dbl ? 1e-3 : 0.5;
  const double tol1 = dbl ? 1e-8 : 2e-3;
  const double tol2 = dbl ? 1e-6 : 2e-3;
  HelixParams p = helix_params_paper();
  // A steeper, faster helix too, so that the angle derivatives are not trivially constant.
  HelixParams q = p;
  q.radius = R(10);
  q.angular_rate = R(0.05);
  q.climb_rate = R(0.4);
  for (const HelixParams& h : {p, q}) {
    for (double t = 1; t <= 290; t += 13.7) {
      const auto rm = helix_reference(h, static_cast<real_t>(t - dt));
      const auto r0 = helix_reference(h, static_cast<real_t>(t));
      const auto rp = helix_reference(h, static_cast<real_t>(t + dt));
      Vec5 d = (rp.eta - rm.eta);
      d[4] = wrap_angle(d[4]);
      const Vec5 fd1 = d / static_cast<real_t>(2 * dt);
      const Vec5 fd2 = (rp.eta_dot - rm.eta_dot) / static_cast<real_t>(2 * dt);
      REQUIRE(static_cast<double>((fd1 - r0.eta_dot).cwiseAbs().maxCoeff()) <= tol1);
      REQUIRE(static_cast<double>((fd2 - r0.eta_ddot).cwiseAbs().maxCoeff()) <= tol2);
    }
  }
}
