#include "sim_host/plant/plant.hpp"

#include <algorithm>

namespace auv::sim {

Vec5d Plant::saturate(const Vec5d& tau) const {
  Vec5d out;
  for (int k = 0; k < 5; ++k) out[k] = std::clamp(tau[k], -spec_.tau_max[k], spec_.tau_max[k]);
  return out;
}

void Plant::derivative(double t, const PlantState& x, const Vec5d& tau, PlantState* dx) const {
  dx->eta = kinematics_J(x.eta) * x.nu;
  const Vec5d force = tau + spec_.disturbance.force(t, x.nu);
  if (!spec_.current.active()) {
    dx->nu = spec_.model.nu_dot(x.eta, x.nu, force);
    return;
  }
  // Damping acts on the velocity relative to the water (see current.hpp).
  const Vec5d nu_r = x.nu - spec_.current.body_velocity(t, x.eta);
  const Model5d& m = spec_.model;
  dx->nu = (force - m.coriolis(x.nu) - m.damping(nu_r) - m.gravity(x.eta)).cwiseQuotient(m.mass);
}

void Plant::step(double t, double dt, const Vec5d& tau_cmd) {
  const Vec5d tau = saturate(tau_cmd);
  PlantState k1, k2, k3, k4, tmp;
  derivative(t, x_, tau, &k1);
  tmp.eta = x_.eta + 0.5 * dt * k1.eta;
  tmp.nu = x_.nu + 0.5 * dt * k1.nu;
  derivative(t + 0.5 * dt, tmp, tau, &k2);
  tmp.eta = x_.eta + 0.5 * dt * k2.eta;
  tmp.nu = x_.nu + 0.5 * dt * k2.nu;
  derivative(t + 0.5 * dt, tmp, tau, &k3);
  tmp.eta = x_.eta + dt * k3.eta;
  tmp.nu = x_.nu + dt * k3.nu;
  derivative(t + dt, tmp, tau, &k4);
  x_.eta += dt / 6.0 * (k1.eta + 2.0 * k2.eta + 2.0 * k3.eta + k4.eta);
  x_.nu += dt / 6.0 * (k1.nu + 2.0 * k2.nu + 2.0 * k3.nu + k4.nu);
}

Vec5d Plant::lumped_disturbance(const Model5d& nominal, double t, const Vec5d& tau_applied) const {
  PlantState dx;
  derivative(t, x_, tau_applied, &dx);
  return nominal.mass.cwiseProduct(dx.nu) + nominal.coriolis(x_.nu) + nominal.damping(x_.nu) -
         tau_applied;
}

}  // namespace auv::sim
