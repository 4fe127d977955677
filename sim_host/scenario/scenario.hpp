// A SIL scenario: the fleet, its formation, the sea, the controller's gains and the run.
// Loaded from TOML (sim_host/scenarios/*.toml); every field is checked and a wrong, missing or
// unknown field is reported with the file, the field and what was expected.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_host/plant/current.hpp"
#include "sim_host/plant/disturbance.hpp"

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

// Scheme (c) gains, optional [astasmc] table; defaults = astasmc_gains_default() (firmware).
struct AstasmcSettings {
  Vec5d lambda, mu, alpha_init, alpha_min, alpha_max, v_max;
  double omega1 = 0, gamma1 = 0, epsilon = 0, leader_gain = 0;
  AstasmcSettings();  // the firmware defaults
};

// Optional [conventional_dlmpc]: scheme (b)'s comparison-law gains and observer.
struct ConventionalSettings {
  Vec5d lambda, kp, kd;
  std::string observer = "leso";
  ConventionalSettings();  // the firmware defaults
};

struct Scenario {
  std::string file;  // where it was loaded from
  std::string name;
  std::string scheme;       // controller scheme name (firmware/control/scheme.hpp)
  double duration = 300.0;  // s
  std::uint64_t seed = 1;

  // Timing (s). The plant step, navigation period and control period must nest.
  double control_period = 0.1;
  double nav_period = 0.02;
  double plant_step = 0.01;
  int horizon = 10;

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

  // Table 2.
  Vec5d q1, qij, q2, r1, r2, kp, kv, lambda1, lambda2;
  double alpha1 = 0.75, beta1 = 0.8, beta2 = 0.7, beta3 = 0.2;
  // Observer kind (observer.kind, optional, default the paper's "fftes") and the linear ESO's
  // bandwidth (observer.leso_bandwidth, optional, rad/s). docs/scenario.md, docs/observer.md.
  std::string observer_kind = "fftes";
  double leso_bandwidth = 1.0;
  AstasmcSettings astasmc;            // optional [astasmc] table
  ConventionalSettings conventional;  // optional [conventional_dlmpc] table
  // Optional [hierarchical_dlmpc]: scheme (a)'s own MPC weights (default: the [gains] ones).
  // Table 2's R1, R2, Q2 do not converge with vehicle set A (docs/solver.md, "Weights").
  Vec5d hier_q1, hier_qij, hier_q2, hier_r1, hier_r2;
  // ... and its first-input safeguards (docs/solver.md, "Velocity box"); defaults = firmware's.
  double hier_model_uncertainty = 0.2;
  double hier_velocity_margin = 0.01;
  double hier_lyapunov_share = 0.5;

  // Optional [mpc] table: DLMPC solver settings (docs/scenario.md). Defaults = the firmware's.
  int mpc_max_sqp_iterations = 2;
  int mpc_max_qp_iterations = 24;
  std::string mpc_input_cost = "offset_free";  // or "literal" (the paper's |u|^2_R)
  double mpc_state_penalty = 1e4;

  std::vector<VehicleSpec> vehicles;
  std::vector<std::vector<double>> adjacency;  // a_ij: i receives from j
};

// Loads and validates a scenario file. Throws ScenarioError naming the field on any problem.
Scenario load_scenario(const std::string& path);

// Checks cross-field consistency of an in-memory scenario (also called by load_scenario).
void validate_scenario(const Scenario& s);

}  // namespace auv::sim
