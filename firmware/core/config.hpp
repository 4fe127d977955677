// Build-time configuration of the controller core: scalar type, fixed maxima, vector typedefs.
//
// Every size in the core is a compile-time constant from this file, so the memory of one
// vehicle's controller is known at link time (no heap, no dynamic Eigen types).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

namespace auv {

// Scalar type of the controller, chosen at configure time (CMake option AUV_REAL_FLOAT):
// double by default, float for vehicle computers with a single-precision FPU.
#if defined(AUV_REAL_FLOAT)
using real_t = float;
#else
using real_t = double;
#endif

inline constexpr std::size_t kDof = 5;              // x, y, z, theta, psi (roll removed)
inline constexpr std::size_t kMaxVehicles = 16;     // largest fleet a scenario may ask for
inline constexpr std::size_t kMaxNeighbours = 8;    // largest in-degree of the formation graph
inline constexpr std::size_t kMaxHorizon = 20;      // largest MPC horizon (samples)
inline constexpr std::size_t kDefaultHorizon = 10;  // Table 2: T = 10 h

using Vec5 = Eigen::Matrix<real_t, 5, 1>;
using Mat5 = Eigen::Matrix<real_t, 5, 5>;
using Vec3 = Eigen::Matrix<real_t, 3, 1>;
using Mat3 = Eigen::Matrix<real_t, 3, 3>;

// Literal helper: keeps float builds free of implicit double promotion (-Wdouble-promotion).
constexpr real_t R(long double v) {
  return static_cast<real_t>(v);
}

// Index of each generalised coordinate in eta = [x y z theta psi] and nu = [u v w q r].
enum Axis : std::size_t { kX = 0, kY = 1, kZ = 2, kTheta = 3, kPsi = 4 };
enum BodyAxis : std::size_t { kU = 0, kV = 1, kW = 2, kQ = 3, kR = 4 };

}  // namespace auv
