#include "firmware/model/vehicle_params.hpp"

#include <cmath>

namespace auv {

VehicleParams vehicle_params_set_a() {
  VehicleParams p;
  p.mass << R(215), R(265), R(265), R(80), R(80);
  p.linear_damping << R(70), R(100), R(100), R(50), R(50);
  p.quadratic_damping << R(100), R(200), R(200), R(100), R(100);
  p.rigid_mass = R(185);
  p.z_g = R(0.01);
  p.z_b = R(-0.01);
  return p;
}

Status validate(const VehicleParams& p) {
  for (int k = 0; k < 5; ++k) {
    if (!std::isfinite(p.mass[k]) || !std::isfinite(p.linear_damping[k]) ||
        !std::isfinite(p.quadratic_damping[k])) {
      return Status::kNonFinite;
    }
    if (p.mass[k] <= R(0) || p.linear_damping[k] < R(0) || p.quadratic_damping[k] < R(0)) {
      return Status::kInvalidArgument;
    }
  }
  if (!std::isfinite(p.rigid_mass) || p.rigid_mass <= R(0)) return Status::kInvalidArgument;
  return Status::kOk;
}

VehicleParams scaled(const VehicleParams& p, const Vec5& mass_factor, const Vec5& linear_factor,
                     const Vec5& quadratic_factor) {
  VehicleParams s = p;
  s.mass = p.mass.cwiseProduct(mass_factor);
  s.linear_damping = p.linear_damping.cwiseProduct(linear_factor);
  s.quadratic_damping = p.quadratic_damping.cwiseProduct(quadratic_factor);
  return s;
}

}  // namespace auv
