// In-process, lockstep SIL: the simulator owns the clock, steps the true plants, samples the
// sensors, hands each vehicle's controller the same messages it would receive over CAN, and
// exchanges the neighbours' trajectory broadcasts. Deterministic for a given scenario + seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "firmware/control/controller_config.hpp"
#include "firmware/control/formation_controller.hpp"
#include "sim_host/plant/plant.hpp"
#include "sim_host/scenario/scenario.hpp"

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
  StepDiagnostics diag;   // what the controller reported
};

struct RunLog {
  std::vector<double> t;                          // control instants (s)
  std::vector<std::vector<VehicleSample>> steps;  // steps[k][i]
  Vec5d nu_max, tau_max;
  double z_min = 0, z_max = 0, theta_max = 0;
};

// Builds vehicle i's controller configuration from the scenario (the "parameter upload").
ControllerConfig controller_config(const Scenario& s, std::size_t i);
// The true plant of vehicle i (nominal scaled by the plant factors and the seeded random
// uncertainty).
PlantSpec plant_spec(const Scenario& s, std::size_t i);

struct RunOptions {
  bool progress = false;  // print a progress line on stderr (for runs longer than a second)
  // Called after every control step, e.g. for a live check; may be empty.
  std::function<void(const RunLog&)> on_step;
  // Called right before / after vehicle i's controller steps at time t_us (e.g. to time the
  // step, to replay it on a copy of the controller, or to record solver instances).
  std::function<void(std::size_t, const FormationController&, time_us)> on_controller_step_begin;
  std::function<void(std::size_t, const FormationController&)> on_controller_step;
};

// Runs the scenario. Throws std::runtime_error if a controller rejects its configuration.
RunLog run_sil(const Scenario& s, const RunOptions& options = {});

}  // namespace auv::sim
