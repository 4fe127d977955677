// A SIL scenario: the fleet, its formation, the sea, the controller's gains and the run.
// Loaded from TOML (sim_host/scenarios/*.toml); every field is checked and a wrong, missing or
// unknown field is reported with the file, the field and what was expected.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/control/controller_config.hpp"
#include "sim_host/faults/fault_spec.hpp"
#include "sim_host/faults/fleet_event.hpp"
#include "sim_host/plant/current.hpp"
#include "sim_host/plant/disturbance.hpp"
#include "sim_host/scenario/mission.hpp"

namespace auv::sim {

// Thrown by load_scenario: what() is "<file>: field '<path>': <problem>".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct VehicleSpec {
  Vec5d eta0 = Vec5d::Zero();    // initial pose [x y z theta psi]
  Vec5d nu0 = Vec5d::Zero();     // initial body velocity
  Vec5d offset = Vec5d::Zero();  // d_ir
};

struct Scenario {
  std::string file;  // where it was loaded from
  std::string name;
  std::string scheme;       // controller scheme name (firmware/control/scheme.hpp)
  double duration = 300.0;  // s
  std::uint64_t seed = 1;

  // Timing (s). The plant step, navigation period and control period must nest. The MPC
  // horizon is not a scenario value: it is kDefaultHorizon, fixed when the firmware is built
  // (timing.horizon may state it and is refused if it says anything else).
  double control_period = 0.1;
  double nav_period = 0.02;
  double plant_step = 0.01;

  // Reference helix (27).
  double helix_radius = 35.0, helix_rate = 0.0, helix_climb = -0.06;
  double helix_x = 0.0, helix_y = 0.0, helix_z0 = -6.0;

  // Nominal vehicle (the controller's model).
  Vec5d mass, linear_damping, quadratic_damping;
  double rigid_mass = 185.0, z_g = 0.01, z_b = -0.01;

  // The plant's parameters relative to nominal: true = nominal * scale * (1 + U(-r, r)).
  Vec5d mass_scale = Vec5d::Constant(0.85), linear_scale = Vec5d::Constant(0.85),
        quadratic_scale = Vec5d::Constant(0.85);
  double random_uncertainty = 0.0;  // r: per-coefficient, per-vehicle, drawn from the seed
  bool restoring_moment = true;     // plant includes (z_G W - z_B B) sin(theta)
  DisturbanceSpec disturbance;
  CurrentSpec current;  // optional [current] table; default: no current (the paper's sea)

  // Navigation noise (standard deviation per component, white, Gaussian).
  Vec5d eta_noise = Vec5d::Zero(), nu_noise = Vec5d::Zero();

  // Limits (Section 5.1) and the position layer's state box.
  Vec5d nu_max, tau_max;
  double z_min = -200.0, z_max = 50.0, theta_max = 0.6;

  // The controller's own settings ([gains], [observer], [astasmc], [conventional_dlmpc],
  // [hierarchical_dlmpc], [mpc]), read straight into the firmware's configuration, whose
  // defaults are the firmware's own. controller_config() adds what is per vehicle (index,
  // offset, neighbours) and what the simulator shares with the controller in double (nominal
  // model, reference, limits, periods, scheme).
  ControllerConfig controller{};
  // Scheme (a)'s own MPC weights ([hierarchical_dlmpc]; default: the firmware's,
  // hierarchical_dlmpc_weights(); Table 2's do not converge with vehicle set A, docs/solver.md).
  MpcWeights hierarchical_weights{};

  // [path] and formation changes (mission.hpp); no [path]: the helix of [reference].
  MissionSpec mission;

  std::vector<VehicleSpec> vehicles;
  std::vector<std::vector<double>> adjacency;  // a_ij: i receives from j

  // Injected faults ([[faults]], docs/scenario.md); empty: a fault-free run.
  std::vector<FaultSpec> faults;
  // Fleet changes ([[fleet_event]]): vehicles lost and joining; empty: the fleet is fixed.
  std::vector<FleetEvent> fleet_events;
};

// Loads and validates a scenario file. Throws ScenarioError naming the field on any problem.
Scenario load_scenario(const std::string& path);

// Checks cross-field consistency of an in-memory scenario (also called by load_scenario).
void validate_scenario(const Scenario& s);

}  // namespace auv::sim
