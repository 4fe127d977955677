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

// The in-degree and horizon maxima size every neighbour plan, trajectory message and
// reassembly buffer; an MCU build may lower them to its fleet (toolchain/arm-none-eabi-cortex-m7
// .cmake: AUV_MAX_NEIGHBOURS, AUV_MAX_HORIZON), and then refuses larger configurations and
// longer trajectory messages.
#ifndef AUV_MAX_NEIGHBOURS
#define AUV_MAX_NEIGHBOURS 8
#endif
#ifndef AUV_MAX_HORIZON
#define AUV_MAX_HORIZON 20
#endif
inline constexpr std::size_t kDof = 5;           // x, y, z, theta, psi (roll removed)
inline constexpr std::size_t kMaxVehicles = 16;  // largest fleet a scenario may ask for
inline constexpr std::size_t kMaxNeighbours = AUV_MAX_NEIGHBOURS;  // largest in-degree
inline constexpr std::size_t kMaxHorizon = AUV_MAX_HORIZON;        // largest horizon (samples)
inline constexpr std::size_t kDefaultHorizon = 10;                 // Table 2: T = 10 h
static_assert(kMaxNeighbours >= 1 && kMaxHorizon >= kDefaultHorizon,
              "the MPC schemes need one neighbour and the default horizon");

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
