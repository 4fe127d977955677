// The backstepping laws (14), (21) and their Lyapunov rates (15), (22) on the nominal model.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "firmware/control/backstepping.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;

namespace {

const Model kModel = nominal_model(vehicle_params_set_a());
const Vec5 kUnbounded = Vec5::Constant(std::numeric_limits<real_t>::infinity());

Vec5 positive_diag(sim::Rng& rng) {
  return test::random_vec5(rng, Vec5::Constant(R(0.2)), Vec5::Constant(R(5)));
}

}  // namespace

TEST_CASE("(15): V_p' = -e^T L1 Kp e under the unbounded virtual law (14)") {
  sim::Rng rng(21);
  for (int n = 0; n < 2000; ++n) {
    const Vec5 eta = test::random_pose(rng);
    const Vec5 e = test::random_pose(rng) * R(0.3);
    const Vec5 eta_r_dot = test::random_velocity(rng);
    const Vec5 l1 = positive_diag(rng), kp = positive_diag(rng);
    VirtualVelocity vv;
    double rate;
    {
      test::NoHeapScope guard;
      vv = position_virtual_law(eta, Vec5::Zero(), e, eta_r_dot, Vec5::Zero(), kp, kUnbounded);
      rate = static_cast<double>(lyapunov_position_rate(eta, e, vv.nu, eta_r_dot, l1));
    }
    const double expect = -static_cast<double>(e.dot(l1.cwiseProduct(kp.cwiseProduct(e))));
    REQUIRE(vv.scale == R(1));
    // Rounding: J^-1 then J on terms of size |Kp e| <= 5 * 50 with 1/cos(theta) <= 2.8.
    REQUIRE(rate == Approx(expect).margin(test::tol(std::fabs(expect) + 1e3, 256)));
  }
}

TEST_CASE("(22): V_v' = -ve^T L2 Kv ve - e^T L1 Kp e under (21) with exact disturbance") {
  sim::Rng rng(22);
  for (int n = 0; n < 2000; ++n) {
    const Vec5 nu = test::random_velocity(rng);
    const Vec5 nu_d = test::random_velocity(rng);
    const Vec5 nu_d_dot = test::random_velocity(rng);
    const Vec5 tau_d = test::random_velocity(rng) * R(50);
    const Vec5 l2 = positive_diag(rng), kv = positive_diag(rng);
    const Vec5 ve = nu - nu_d;
    // The unbounded law: an infinite box.
    const VirtualForce vf = velocity_virtual_law(kModel, nu, nu_d, nu_d_dot, tau_d, kv, kUnbounded);
    const double part = static_cast<double>(
        lyapunov_velocity_rate_part(kModel, nu, ve, nu_d_dot, tau_d, vf.tau, l2));
    const double expect = -static_cast<double>(ve.dot(l2.cwiseProduct(kv.cwiseProduct(ve))));
    REQUIRE(vf.scale == R(1));
    // Forces up to ~1e3 N divided by m ~ 200: rounding ~ eps * 5 per component.
    REQUIRE(part == Approx(expect).margin(test::tol(std::fabs(expect) + 10, 256)));
    // The paper's (22) adds V_p' along (14), i.e. (15); the sum is then exactly (22).
  }
}

TEST_CASE("bounded laws: inside the box, V' = -s(...) < 0 whenever the feed-forward fits") {
  sim::Rng rng(23);
  Vec5 nu_max;
  nu_max << R(2), R(1.2), R(0.7), R(0.1), R(0.3);
  const Vec5 l1 = Vec5::Ones();
  Vec5 kp;
  kp << R(5), R(5), R(5), R(1), R(1);
  int scaled = 0;
  for (int n = 0; n < 2000; ++n) {
    Vec5 eta = test::random_pose(rng);
    eta[3] *= R(0.3);                       // |theta| <= 0.36: the paper's reference is at 0.11 rad
    const Vec5 e = test::random_pose(rng);  // up to 50 m: condition (24) fails badly
    // A reference velocity that fits the box in the body frame (Theorem 2's premise).
    const Vec5 body_ref = test::random_vec5(rng, -nu_max * R(0.5), nu_max * R(0.5));
    const Vec5 eta_r_dot = kinematics_J(eta) * body_ref;
    const VirtualVelocity vv =
        position_virtual_law(eta, Vec5::Zero(), e, eta_r_dot, Vec5::Zero(), kp, nu_max);
    REQUIRE(vv.ff_fits);
    for (int k = 0; k < 5; ++k) {
      REQUIRE(std::fabs(vv.nu[k]) <= nu_max[k] * (1 + test::tol(1.0)));
    }
    const double rate = static_cast<double>(lyapunov_position_rate(eta, e, vv.nu, eta_r_dot, l1));
    const double full = static_cast<double>(e.dot(l1.cwiseProduct(kp.cwiseProduct(e))));
    REQUIRE(vv.scale > R(0));
    REQUIRE(rate == Approx(-static_cast<double>(vv.scale) * full).margin(test::tol(full, 512)));
    REQUIRE(rate < 0.0);
    if (vv.scale < R(1)) ++scaled;
  }
  REQUIRE(scaled > 1000);  // the test really exercised the bounded branch
}

TEST_CASE("nu_d' of the position law matches a finite difference along a motion") {
  // Vehicle moving with a constant body velocity; the law's analytic derivative (s = 1, as in
  // steady tracking) against a central difference of nu_vir(t).
  Vec5 kp;
  kp << R(0.5), R(0.5), R(0.5), R(0.2), R(0.2);
  auto eta_at = [&](double t) {
    Vec5 e;
    e << static_cast<real_t>(t), static_cast<real_t>(0.2 * t), static_cast<real_t>(-0.1 * t),
        static_cast<real_t>(0.1 + 0.02 * t), static_cast<real_t>(1 + 0.05 * t);
    return e;
  };
  auto ref_at = [](double t, Vec5* r, Vec5* rd, Vec5* rdd) {
    *r << static_cast<real_t>(3 * std::sin(0.1 * t)), static_cast<real_t>(t), R(0), R(0.1),
        static_cast<real_t>(0.05 * t);
    *rd << static_cast<real_t>(0.3 * std::cos(0.1 * t)), R(1), R(0), R(0), R(0.05);
    *rdd << static_cast<real_t>(-0.03 * std::sin(0.1 * t)), R(0), R(0), R(0), R(0);
  };
  const Vec5 big = Vec5::Constant(R(1e6));
  const double dt = sizeof(real_t) == 8 ? 1e-5 : 1e-2;
  for (int n = 0; n < 50; ++n) {
    const double t = 0.5 * n;
    auto law = [&](double tt) {
      Vec5 r, rd, rdd;
      ref_at(tt, &r, &rd, &rdd);
      const Vec5 eta = eta_at(tt);
      const Vec5 eta_dot = (Vec5() << R(1), R(0.2), R(-0.1), R(0.02), R(0.05)).finished();
      return position_virtual_law(eta, eta_dot, pose_error(eta, r), rd, rdd, kp, big);
    };
    const Vec5 fd = (law(t + dt).nu - law(t - dt).nu) / static_cast<real_t>(2 * dt);
    const double bound = sizeof(real_t) == 8 ? 1e-6 : 5e-3;
    REQUIRE(static_cast<double>((fd - law(t).nu_dot).cwiseAbs().maxCoeff()) <= bound);
  }
}

TEST_CASE("box_scale returns the largest admissible s and flags an infeasible feed-forward") {
  const Vec5 lim = Vec5::Ones();
  Vec5 ff = Vec5::Zero(), fb = Vec5::Zero();
  fb[0] = R(4);   // |0 + 4 s| <= 1  =>  s = 0.25
  fb[1] = R(-2);  // s <= 0.5
  BoxScale b = box_scale(ff, fb, lim);
  REQUIRE(b.ff_fits);
  REQUIRE(static_cast<double>(b.s) == Approx(0.25));
  ff[2] = R(1.5);
  b = box_scale(ff, fb, lim);
  REQUIRE_FALSE(b.ff_fits);
}
