// In-process, lockstep SIL: the fleet loop (fleet_loop.hpp) with every vehicle's program (the
// firmware's VehicleApp) in this process, handed the messages it would receive over CAN as its
// decoder would deliver them, the neighbours' trajectory broadcasts exchanged directly.
// Deterministic for a given scenario + seed; equal to the CAN SIL's run bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/control/controller_config.hpp"
#include "firmware/control/formation_controller.hpp"
#include "sim_host/runner/fleet.hpp"
#include "sim_host/runner/run_log.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// Builds vehicle i's controller configuration from the scenario (the "parameter upload").
ControllerConfig controller_config(const Scenario& s, std::size_t i);
// Vehicle i's whole program configuration: the controller's and the vehicle loop's timeouts
// (what its vehicle file says, sim_host/can_sil/vehicle_file.hpp).
AppConfig vehicle_app_config(const Scenario& s, std::size_t i);

struct RunOptions {
  bool progress = false;  // print a progress line on stderr (for runs longer than a second)
  // Called after every control step, e.g. for a live check; may be empty.
  std::function<void(const RunLog&)> on_step;
  // Called right before / after vehicle i's step at time t_us, its inputs applied (e.g. to time
  // the step, to replay it on a copy of the controller, or to record solver instances); the
  // controller steps in between unless the vehicle's mode is safe or idle.
  std::function<void(std::size_t, const FormationController&, time_us)> on_controller_step_begin;
  std::function<void(std::size_t, const FormationController&)> on_controller_step;
};

// Runs the scenario. Throws std::runtime_error if a controller rejects its configuration.
RunLog run_sil(const Scenario& s, const RunOptions& options = {});

// "" if run_sil() can honour every fault of s, else why not, naming the field: a node fault
// (node_kill, node_stop) stops the vehicle firmware, which only the CAN SIL runs. run_sil()
// throws ScenarioError with this message.
std::string in_process_refusal(const Scenario& s);

}  // namespace auv::sim
