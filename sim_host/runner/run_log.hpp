// What a SIL run records: every vehicle's true state, command and diagnostics at every control
// instant, and the limits the metrics check them against.
#pragma once

#include <Eigen/Core>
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
};

struct RunLog {
  std::vector<double> t;                          // control instants (s)
  std::vector<std::vector<VehicleSample>> steps;  // steps[k][i]
  Vec5d nu_max, tau_max;
  double z_min = 0, z_max = 0, theta_max = 0;
};

}  // namespace auv::sim
