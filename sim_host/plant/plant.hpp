// The true vehicle: dynamics (2) with the plant's own parameters, the disturbance (26),
// actuator saturation, integrated with classical RK4. Always double precision: this is the
// simulator's ground truth, never seen by the controller except through sensors.
#pragma once

#include <Eigen/Core>

#include "firmware/model/auv_model.hpp"
#include "sim_host/plant/current.hpp"
#include "sim_host/plant/disturbance.hpp"

namespace auv::sim {

using Model5d = ModelT<double>;

struct PlantState {
  Vec5d eta = Vec5d::Zero();
  Vec5d nu = Vec5d::Zero();
};

struct PlantSpec {
  Model5d model{};  // true M, C, D coefficients and restoring moment
  DisturbanceSpec disturbance{};
  Vec5d tau_max = Vec5d::Constant(500.0);  // actuator saturation (N, N m)
  CurrentSpec current{};                   // earth-frame ocean current (zero: none)
};

class Plant {
 public:
  Plant(const PlantSpec& spec, const PlantState& initial) : spec_(spec), x_(initial) {}

  // Advances the state by dt with the commanded force held constant (zero-order hold),
  // after saturating it to the actuators' limits. t is the time at the start of the step.
  void step(double t, double dt, const Vec5d& tau_cmd);

  // State derivative at (t, x) with the applied force tau (already saturated).
  void derivative(double t, const PlantState& x, const Vec5d& tau, PlantState* dx) const;

  // Body-frame lumped disturbance relative to a nominal model, as in (4):
  // tau_d = M* nu' + C*(nu) nu + D*(nu) nu - tau, with the true nu' at the current state.
  Vec5d lumped_disturbance(const Model5d& nominal, double t, const Vec5d& tau_applied) const;

  // Kinetic energy 1/2 nu^T M nu of the true vehicle.
  double kinetic_energy() const { return 0.5 * x_.nu.dot(spec_.model.mass.cwiseProduct(x_.nu)); }

  Vec5d saturate(const Vec5d& tau) const;
  const PlantState& state() const { return x_; }
  // Puts the vehicle at x (a vehicle stopped when it leaves the fleet, or launched when it joins).
  void reset(const PlantState& x) { x_ = x; }
  const PlantSpec& spec() const { return spec_; }

 private:
  PlantSpec spec_;
  PlantState x_;
};

}  // namespace auv::sim
