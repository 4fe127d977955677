// What a SIL run records: every vehicle's true state, command and diagnostics at every control
// instant, and the limits the metrics check them against.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/plant/disturbance.hpp"  // Vec5d

namespace auv::sim {

// One vehicle at one control instant.
struct VehicleSample {
  Vec5d eta, nu;          // true state
  Vec5d tau_cmd;          // commanded by the controller for the next h
  Vec5d tau_applied;      // after actuator saturation
  Vec5d eta_ref;          // eta_ir = eta_r + d_ir
  Vec5d eta_error;        // eta - eta_ir, angles wrapped
  double position_error;  // |p - p_ir| (m)
  Vec5d tau_d_true;       // true lumped disturbance (4) w.r.t. the nominal model (truth only)
  StepDiagnostics diag;   // what the controller reported (empty when it is not visible)
  bool present = true;    // in the fleet ([[fleet_event]]); an absent sample is not measured
};

// The force, velocity and state boxes checked on the true state at every plant step (not only
// at the control instants): a state can leave a box between two samples and come back.
struct PlantRateBoxes {
  double step = 0;          // plant step (s): each count below lasts this long
  long force_steps = 0;     // (plant step, vehicle, axis) with held |tau_cmd| > tau_max
  long velocity_steps = 0;  // (plant step, vehicle, axis) with |nu| > nu_max
  long state_steps =
      0;  // (plant step, vehicle) with z outside [z_min, z_max] or |theta| > theta_max
  Vec5d velocity_excess = Vec5d::Zero();  // largest |nu| - nu_max per axis (0: never outside)
  double force_excess = 0;                // largest |tau_cmd| - tau_max over the axes (N or N m)
  double depth_excess = 0;                // largest distance of z outside [z_min, z_max] (m)
  double pitch_excess = 0;                // largest |theta| - theta_max (rad)
};

struct RunLog {
  std::vector<double> t;                          // control instants (s)
  std::vector<std::vector<VehicleSample>> steps;  // steps[k][i]
  Vec5d nu_max, tau_max;
  double z_min = 0, z_max = 0, theta_max = 0;
  PlantRateBoxes plant_rate;

  // One vehicle's true state and held command at one plant step, against the boxes above.
  void check_plant_step(const Vec5d& eta, const Vec5d& nu, const Vec5d& tau_cmd) {
    PlantRateBoxes& b = plant_rate;
    for (int a = 0; a < 5; ++a) {
      const double f = std::fabs(tau_cmd[a]) - tau_max[a];
      if (std::fabs(tau_cmd[a]) > tau_max[a] * (1 + 1e-9)) {
        ++b.force_steps;
        b.force_excess = std::max(b.force_excess, f);
      }
      const double v = std::fabs(nu[a]) - nu_max[a];
      if (std::fabs(nu[a]) > nu_max[a] * (1 + 1e-9)) {
        ++b.velocity_steps;
        b.velocity_excess[a] = std::max(b.velocity_excess[a], v);
      }
    }
    const double dz = std::max(z_min - eta[2], eta[2] - z_max);
    const double dtheta = std::fabs(eta[3]) - theta_max;
    if (dz > 0 || dtheta > 0) {
      ++b.state_steps;
      b.depth_excess = std::max(b.depth_excess, dz);
      b.pitch_excess = std::max(b.pitch_excess, dtheta);
    }
  }
};

}  // namespace auv::sim
