// Properties of the nominal 5-DOF model (1)-(3) that every later layer relies on.
#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/model/auv_model.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;

namespace {
const Model kModel = nominal_model(vehicle_params_set_a());
}

TEST_CASE("C(nu) is skew-symmetric: nu^T C(nu) nu = 0 for random nu") {
  sim::Rng rng(11);
  for (int n = 0; n < 1000; ++n) {
    const Vec5 nu = test::random_velocity(rng);
    Mat5 c;
    double power;
    {
      test::NoHeapScope guard;
      c = kModel.C(nu);
      power = static_cast<double>(nu.dot(c * nu));
    }
    // |nu^T C nu| is a sum of cancelling products of size m * |nu|^3 ~ 265 * 8.
    REQUIRE(std::fabs(power) <= test::tol(265.0 * 8.0));
    REQUIRE((c + c.transpose()).cwiseAbs().maxCoeff() == Approx(0.0).margin(0.0));
    REQUIRE((c * nu - kModel.coriolis(nu)).cwiseAbs().maxCoeff() <= test::tol(265.0 * 4.0));
  }
}

TEST_CASE("D(nu) is positive definite (diagonal, positive) for random nu") {
  sim::Rng rng(12);
  for (int n = 0; n < 1000; ++n) {
    const Vec5 nu = test::random_velocity(rng);
    const Mat5 d = kModel.D(nu);
    REQUIRE((d - Mat5(d.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0);
    REQUIRE(d.diagonal().minCoeff() >= kModel.d_lin.minCoeff());
    REQUIRE(static_cast<double>(nu.dot(d * nu)) >= 0.0);
  }
}

TEST_CASE("J's position block is orthonormal and J^-1 J = I") {
  sim::Rng rng(13);
  for (int n = 0; n < 1000; ++n) {
    const Vec5 eta = test::random_pose(rng);
    const Mat5 j = kinematics_J(eta);
    const Mat3 r = j.topLeftCorner<3, 3>();
    REQUIRE((r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() <= test::tol(1.0, 16));
    REQUIRE(std::fabs(static_cast<double>(r.determinant()) - 1.0) <= test::tol(1.0, 16));
    // |theta| <= 1.2 rad: 1/cos(theta) <= 2.8, so J^-1 J is exact to a few ulps.
    const Mat5 prod = kinematics_J_inv(eta) * j;
    REQUIRE((prod - Mat5::Identity()).cwiseAbs().maxCoeff() <= test::tol(3.0, 16));
  }
}

TEST_CASE("J-dot matches a central finite difference of J along a trajectory") {
  // Trajectory eta(t) with all angles moving; the O(dt^2) truncation error of the central
  // difference bounds the agreement: |J'''| dt^2 / 6 with dt = 1e-4 (double) / 1e-2 (float).
  const double dt = sizeof(real_t) == 8 ? 1e-4 : 1e-2;
  auto eta_at = [](double t) {
    Vec5 e;
    e << R(3) * static_cast<real_t>(t), R(0), R(0), static_cast<real_t>(0.6 * std::sin(0.7 * t)),
        static_cast<real_t>(2.0 * std::cos(0.4 * t) + 0.3 * t);
    return e;
  };
  auto eta_dot_at = [](double t) {
    Vec5 e;
    e << R(3), R(0), R(0), static_cast<real_t>(0.42 * std::cos(0.7 * t)),
        static_cast<real_t>(-0.8 * std::sin(0.4 * t) + 0.3);
    return e;
  };
  for (int n = 0; n <= 100; ++n) {
    const double t = 0.2 * n;
    const Mat5 fd =
        (kinematics_J(eta_at(t + dt)) - kinematics_J(eta_at(t - dt))) / static_cast<real_t>(2 * dt);
    const Mat5 an = kinematics_J_dot(eta_at(t), eta_dot_at(t));
    const double bound = sizeof(real_t) == 8 ? 1e-7 : 2e-3;
    REQUIRE((fd - an).cwiseAbs().maxCoeff() <= bound);
  }
}

TEST_CASE("set A is valid data and scaling multiplies every coefficient") {
  const VehicleParams a = vehicle_params_set_a();
  REQUIRE(validate(a) == Status::kOk);
  const VehicleParams s =
      scaled(a, Vec5::Constant(R(0.85)), Vec5::Constant(R(0.85)), Vec5::Constant(R(0.85)));
  REQUIRE(static_cast<double>(s.mass[0]) == Approx(215 * 0.85));
  REQUIRE(static_cast<double>(s.quadratic_damping[1]) == Approx(200 * 0.85));
  VehicleParams bad = a;
  bad.mass[2] = R(-1);
  REQUIRE(validate(bad) == Status::kInvalidArgument);
}
