#include "sim_host/runner/fleet.hpp"

#include <cmath>

#include "firmware/core/math.hpp"

namespace auv::sim {

HelixParams helix_params(const Scenario& s) {
  HelixParams ref;
  ref.radius = static_cast<real_t>(s.helix_radius);
  ref.angular_rate = static_cast<real_t>(s.helix_rate);
  ref.climb_rate = static_cast<real_t>(s.helix_climb);
  ref.x_centre = static_cast<real_t>(s.helix_x);
  ref.y_centre = static_cast<real_t>(s.helix_y);
  ref.z0 = static_cast<real_t>(s.helix_z0);
  return ref;
}

ReferencePath reference_path(const Scenario& s) {
  return s.mission.has_path ? s.mission.path : helix_path(helix_params(s));
}

Vec5d slot_offset(const Scenario& s, std::size_t i, double t) {
  Vec5d d = s.vehicles[i].offset;
  for (const FormationChangeSpec& c : s.mission.changes) {
    if (t <= c.time) break;
    const double u = std::fmin(1.0, (t - c.time) / c.duration);
    const double w = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    d += w * (c.offsets[i] - d);
    if (u < 1.0) break;
  }
  return d;
}

PlantSpec plant_spec(const Scenario& s, std::size_t i) {
  Rng rng(sub_seed(s.seed, 1, i));
  auto perturb = [&](const Vec5d& nominal, const Vec5d& scale) {
    Vec5d out;
    for (int k = 0; k < 5; ++k) {
      const double u =
          s.random_uncertainty > 0 ? rng.uniform(-s.random_uncertainty, s.random_uncertainty) : 0.0;
      out[k] = nominal[k] * scale[k] * (1.0 + u);
    }
    return out;
  };
  PlantSpec p;
  const double g = 9.81;
  const double w = s.rigid_mass * g;  // neutrally buoyant: W = B
  p.model =
      make_model<double>(perturb(s.mass, s.mass_scale), perturb(s.linear_damping, s.linear_scale),
                         perturb(s.quadratic_damping, s.quadratic_scale),
                         s.restoring_moment ? (s.z_g * w - s.z_b * w) : 0.0);
  p.disturbance = s.disturbance;
  p.tau_max = s.tau_max;
  p.current = s.current;
  return p;
}

Fleet::Fleet(const Scenario& s)
    : s_(s), nominal_(make_model<double>(s.mass, s.linear_damping, s.quadratic_damping, 0.0)) {
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    PlantState x0;
    x0.eta = s.vehicles[i].eta0;
    x0.nu = s.vehicles[i].nu0;
    plants_.emplace_back(plant_spec(s, i), x0);
    nav_rng_.emplace_back(sub_seed(s.seed, 2, i));
    present_.push_back(auv::sim::in_fleet(s.fleet_events, i, 0.0));
  }
}

void Fleet::apply_fleet_events(double t) {
  for (std::size_t i = 0; i < plants_.size(); ++i) {
    const bool now = auv::sim::in_fleet(s_.fleet_events, i, t);
    if (now == present_[i]) continue;
    PlantState x = plants_[i].state();
    x.nu = Vec5d::Zero();
    if (now) {
      // The joining event in force at t (the last "joins" of this vehicle not after t).
      for (const FleetEvent& e : s_.fleet_events) {
        if (e.vehicle == i && e.kind == FleetEventKind::kJoins && e.at <= t + 1e-9 && e.has_pose) {
          x.eta = e.pose;
        }
      }
    }
    plants_[i].reset(x);
    present_[i] = now;
  }
}

NavSolution Fleet::navigation(std::size_t i, time_us t) {
  NavSolution nav;
  nav.stamp = t;
  const PlantState& x = plants_[i].state();
  Vec5d eta = x.eta, nu = x.nu;
  for (int a = 0; a < 5; ++a) {
    if (s_.eta_noise[a] > 0) eta[a] += s_.eta_noise[a] * nav_rng_[i].normal();
    if (s_.nu_noise[a] > 0) nu[a] += s_.nu_noise[a] * nav_rng_[i].normal();
  }
  eta[kPsi] = std::remainder(eta[kPsi], 2.0 * M_PI);
  nav.eta = eta.cast<real_t>();
  nav.nu = nu.cast<real_t>();
  return nav;
}

VehicleSample Fleet::sample(std::size_t i, double t, const ReferenceSample& r, const Vec5d& tau_cmd,
                            const Vec5d& tau_delivered, const StepDiagnostics& diag) const {
  VehicleSample v;
  const PlantState& x = plants_[i].state();
  v.eta = x.eta;
  v.nu = x.nu;
  v.tau_cmd = tau_cmd;
  v.tau_applied = plants_[i].saturate(tau_delivered);
  v.eta_ref = r.eta.cast<double>() + slot_offset(s_, i, t);
  v.eta_error = x.eta - v.eta_ref;
  v.eta_error[kTheta] = std::remainder(v.eta_error[kTheta], 2.0 * M_PI);
  v.eta_error[kPsi] = std::remainder(v.eta_error[kPsi], 2.0 * M_PI);
  v.position_error = v.eta_error.head<3>().norm();
  v.tau_d_true = plants_[i].lumped_disturbance(nominal_, t, v.tau_applied);
  v.diag = diag;
  v.present = present_[i];
  return v;
}

void Fleet::step(double t, double dt, const std::vector<Vec5d>& tau_hold) {
  for (std::size_t i = 0; i < plants_.size(); ++i) {
    if (present_[i]) plants_[i].step(t, dt, tau_hold[i]);
  }
}

}  // namespace auv::sim
