// Everything one vehicle's controller is configured with. Plain data, copied in at init.
#pragma once

#include <cstdint>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/backstepping.hpp"
#include "firmware/control/mpc/solver_settings.hpp"
#include "firmware/control/scheme.hpp"
#include "firmware/core/config.hpp"
#include "firmware/formation/formation.hpp"
#include "firmware/formation/offset_schedule.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/observer/observer_settings.hpp"
#include "firmware/reference/path.hpp"

namespace auv {

// Box limits (Section 5.1) and the state box (11d) of the position layer.
struct Limits {
  Vec5 nu_max;   // |nu_k| <= nu_max_k: 2, 1.2, 0.7 m/s, 0.1, 0.3 rad/s
  Vec5 tau_max;  // |tau_k| <= tau_max_k: 500 N (N m)
  real_t z_min;  // depth box (m), z up as in (27)
  real_t z_max;
  real_t theta_max;  // |theta| <= theta_max (rad), keeps J invertible
};

// MPC weights of Table 2 (diagonals). Used by the DLMPC layers.
struct MpcWeights {
  Vec5 q1;   // Q_i1 tracking
  Vec5 qij;  // Q_ij formation
  Vec5 q2;   // Q_i2 velocity tracking
  Vec5 r1;   // R_i1
  Vec5 r2;   // R_i2
};

// Scheme (a)'s weights when a configuration gives none of its own (docs/solver.md, "Weights").
// Table 2's position weights, with the attitude weight of Q1 raised to 3e4: in the transit the
// position layer otherwise pitches and yaws to the velocity box's diagonal and the way back at
// the rate limits (0.1 rad/s pitch, 0.3 rad/s yaw) takes longer than the 1 s horizon sees, so
// the attitude, not the position, sets the convergence time. R1, R2 and Q2 retuned for vehicle
// set A: with Table 2's values (R1 = 1e-2, R2 = 1e-1, angular Q2 = 10) the layers do not
// converge on that vehicle (the velocity layer barely moves the force off its feed-forward).
MpcWeights hierarchical_dlmpc_weights();

// Largest |nu_k| the position layer may plan (see MpcSettings::force_share): min of nu_max and
// the force- and Munk-limited speeds; an undamped axis (zero damping, which validation
// allows) is limited by nu_max alone.
Vec5 force_limited_velocity(const VehicleParams& p, const Limits& l, real_t force_share,
                            real_t munk_share);

// Observer gains of Table 2.
struct ObserverGains {
  // Defaults: Table 2, so a configuration that does not set them is still a valid observer.
  real_t alpha1 = R(0.75);
  real_t beta1 = R(0.8);
  real_t beta2 = R(0.7);
  real_t beta3 = R(0.2);
};

// Solver settings of the DLMPC layers (docs/solver.md, scenario table [mpc]).
struct MpcSettings {
  SolverSettings position{};  // position layer (10)-(11)
  SolverSettings velocity{};  // velocity layer (17)-(18)
  // Riccati factorisations per control step over both layers (0: each layer only its own
  // cap): the position layer gets at most the budget less velocity_qp_reserve, the velocity
  // layer what the position layer left, each at most its own cap and at least one. The
  // defaults bound the M7's capped step below its budget (docs/targets.md, Budgets) and leave
  // the velocity layer at least 16 after a capped position solve: 40 in double (the position
  // layer keeps its own cap, 24), 31 in float (the position layer gets 15; a float
  // factorisation costs about as many instructions as a double one, the float budget is lower).
  std::uint16_t step_qp_iterations = sizeof(real_t) == 8 ? 40 : 31;
  std::uint16_t velocity_qp_reserve = 16;
  // false (default): input term |u - u_ff|^2_R, u_ff the feed-forward holding the reference;
  // true: the paper's literal |u|^2_R (steady offset, see docs/solver.md).
  bool literal_input_cost = false;
  // Velocity layer, first input (docs/solver.md, "Velocity box"): tau_0 is confined to the
  // forces whose one-step (Euler) velocity stays inside (1 - velocity_margin) nu_max even if
  // the vehicle's inertia is up to `model_uncertainty` below the model's (the paper's plant is
  // 0.85 x nominal: 1/0.85 - 1 = 0.18).
  real_t model_uncertainty = R(0.2);
  // Share kappa in (0, 1] of the bounded virtual laws' Lyapunov decrease that (16'), (23')
  // demand: V' <= -kappa s e^T L Kp e. kappa = 1 forces the first input onto the saturated
  // law's corner of the box (greedy, bang-bang in the transient); any kappa > 0 keeps V' < 0.
  real_t lyapunov_share = R(0.5);
  // Share of nu_max the velocity layer keeps free: 0.05 leaves room for the Coriolis coupling
  // of a pitch or yaw recovery at the rate limits (with 0.01, one to seven 10 Hz samples of the
  // paper run leave the velocity box once the attitude is weighted as above).
  real_t velocity_margin = R(0.05);
  // Force-aware velocity box of the position layer (docs/solver.md, "Velocity box"): per
  // translational axis, the speed the model's damping lets force_share of tau_max hold, and
  // the Munk moments of diagonal motion, (m22 - m11) u v and (m11 - m33) u w, kept within
  // munk_share of the yaw and pitch moments. 0 switches a share off.
  real_t force_share = R(0);
  real_t munk_share = R(0);
  // Position layer's plan box from the state (docs/solver.md, "Velocity box"): v and w capped
  // so that the Munk moments (m22 - m11) u v, (m11 - m33) u w at the larger of the measured and
  // the reference surge stay within these shares of the yaw and pitch moment limits; per body
  // axis, the speed toward the slot held to what brake_share of tau_max stops within the
  // remaining error (1: the time-optimal stop at full thrust on the nominal mass; the damping
  // the curve ignores brakes too). 0 switches one off.
  real_t munk_yaw_share = R(0.7);
  real_t munk_pitch_share = R(0.6);
  real_t brake_share = R(1);
  // Formation coupling of the position layer, gated by the slot errors: a_ij is scaled by
  // 1 / (1 + |e_j|^2 / (coupling_radius^2 + |e_i|^2)), e_j the neighbour's own slot error (from
  // its broadcast: target_j - eta_ir = eta_j - eta_jr), e_i ours (positions). A vehicle near its
  // slot is not held back by a neighbour still far from its own; near the slots, and for the
  // vehicle that is behind, the full Qij couples the fleet. 0 switches the gate off.
  real_t coupling_radius = R(0.2);
  // Attitude rate budget of the position layer (docs/solver.md, "Attitude budget"): pitch and
  // yaw may leave their reference by at most share * (rate limit) * (time left), the time left
  // being the largest body-axis error over the plan's speed on that axis; the attitude weight
  // of Q1 is divided by (budget / attitude_floor)^2 while the budget is above the floor. Far
  // from the slot the vehicle may pitch (yaw) to use the velocity box's diagonals; the box
  // shrinks with the error, so the way back fits the rate limit. 0 switches an axis off.
  real_t pitch_budget_share = R(0);
  real_t yaw_budget_share = R(0.5);
  real_t attitude_floor = R(0.05);  // rad: the budget never falls below it
};

// Scheme (b), conventional DLMPC [30]: gains of the backstepping law behind its contraction
// constraint, and its observer (the linear ESO of [30]'s public code). docs/baselines.md.
struct ConventionalDlmpcSettings {
  // Best of the sweep in docs/baselines.md (ranked on the two Table 3 metrics).
  Vec5 lambda = Vec5::Constant(R(4));  // eta'_rr = eta_ir' - Lambda e (1/s)
  Vec5 kp = (Vec5() << R(50), R(50), R(50), R(20), R(20)).finished();       // N/m, N m/rad
  Vec5 kd = (Vec5() << R(800), R(800), R(800), R(200), R(200)).finished();  // N s/m, N m s/rad
  ObserverKind observer_kind = ObserverKind::kLeso;
};

struct ControllerConfig {
  std::uint8_t vehicle_index = 0;  // 0-based
  Scheme scheme = Scheme::kBackstepping;
  VehicleParams nominal{};          // M*, C*, D* come from here
  ReferencePath reference{};        // the virtual leader's path: helix (27) or route
  Vec5 offset = Vec5::Zero();       // d_ir (before the first formation change)
  OffsetSchedule offset_changes{};  // formation changes in flight (offset_schedule.hpp)
  NeighbourSet neighbours{};
  BacksteppingGains gains{};
  MpcWeights weights{};
  ObserverGains observer{};
  ObserverKind observer_kind = ObserverKind::kFftes;  // docs/observer.md
  real_t leso_bandwidth = R(1.0);                     // rad/s, kind leso only
  Limits limits{};
  time_us control_period = 100000;  // h = 0.1 s
  time_us nav_period = 20000;       // navigation samples at 50 Hz
  std::uint8_t horizon = static_cast<std::uint8_t>(kDefaultHorizon);
  AstasmcGains astasmc = astasmc_gains_default();  // scheme (c) only
  MpcSettings mpc{};
  ConventionalDlmpcSettings conventional{};  // scheme (b) only
};

// The observer's settings as configured (gains, kind, nav period). check() of the result says
// which observer gain check a configuration fails.
ObserverSettings observer_settings(const ControllerConfig& c);

// Share of the velocity box a reference path may use (the rest is left to the formation and
// disturbance corrections) and the along-path acceleration a time law may ask for.
inline constexpr real_t kPathBoxShare = R(0.8);
inline constexpr real_t kPathAccelMax = R(0.2);  // m/s^2

// What a reference path must stay inside, from the controller's limits.
PathLimits path_limits(const Limits& l);

// What a formation change may do: the share of the speed box the path leaves free, and the
// path's acceleration limit.
OffsetBounds offset_bounds(const Limits& l);

// Checks ranges that every scheme relies on (positive gains and limits, horizon, periods).
Status validate(const ControllerConfig& c);

}  // namespace auv
