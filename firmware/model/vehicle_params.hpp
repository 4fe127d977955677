// Hydrodynamic parameter set of one vehicle (diagonal 5-DOF model, roll removed).
//
// The parameters are data: the default set A is defined once in vehicle_params.cpp with its
// source; the simulator loads other sets from scenario files and scales them for the plant.
#pragma once

#include "firmware/core/config.hpp"
#include "firmware/core/status.hpp"

namespace auv {

struct VehicleParams {
  // Rigid-body plus added mass / inertia on the diagonal of M: [m11 m22 m33 m55 m66]
  // (kg, kg, kg, kg m^2, kg m^2).
  Vec5 mass;
  // Linear damping D_l = diag(X_u, Y_v, Z_w, M_q, N_r), positive (N s/m, N m s/rad).
  Vec5 linear_damping;
  // Quadratic damping D_q = diag(X_u|u|, ...), positive; D(nu) = diag(D_l + D_q |nu|).
  Vec5 quadratic_damping;
  real_t rigid_mass;  // m (kg), for the weight W = m g
  real_t z_g;         // centre of gravity below the body origin (m)
  real_t z_b;         // centre of buoyancy (m)
};

// Set A (docs/model.md): fully actuated torpedo-type AUV after Repoulias & Papadopoulos,
// Ocean Engineering 34 (2007), extended to 5-DOF as in public AUV formation simulations.
VehicleParams vehicle_params_set_a();

// Checks that every mass and damping coefficient is finite and positive (damping >= 0).
Status validate(const VehicleParams& p);

// Returns p with M, C and D coefficients multiplied by the per-coefficient factors
// (C is built from M, so it scales with it). Used to build the plant's "true" parameters.
VehicleParams scaled(const VehicleParams& p, const Vec5& mass_factor, const Vec5& linear_factor,
                     const Vec5& quadratic_factor);

}  // namespace auv

#include "firmware/model/auv_model.hpp"

namespace auv {

// The controller's nominal model: M*, C*, D* from p, and g(eta) = 0 as the paper assumes.
inline Model nominal_model(const VehicleParams& p) {
  return make_model<real_t>(p.mass, p.linear_damping, p.quadratic_damping, R(0));
}

}  // namespace auv
