// The in-box limit: per vehicle, the shortest time in which any controller could bring the true
// plant from the scenario's initial state into the convergence band around its moving formation
// slot (|p - p_ir| <= 0.2 m, |theta~|, |psi~| <= 0.05 rad) and keep it there over a hold window,
// inside the same force, velocity and state boxes the controllers get. A minimum-time optimal
// control problem, solved offline with IPOPT (direct multiple shooting, free final time).
//
// It is a lower bound on the convergence time of docs/metrics.md for that vehicle, up to the
// discretisation: the force is piecewise constant on K equal intervals of the transit and the
// boxes are imposed at the nodes; "forever" is relaxed to the hold window; the neighbours are
// ignored (the slot is the reference's, eta_r + d_ir).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim_host/plant/plant.hpp"
#include "sim_host/runner/run_log.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

struct MinTimeOptions {
  int intervals = 80;       // K: transit intervals (force held on each)
  int substeps = 4;         // RK4 steps of the plant per interval
  double hold = 5.0;        // s: window after arrival during which the band must hold
  int hold_intervals = 25;  // intervals of the hold window
  // Width of tanh(nu / eps) standing in for sign(nu) in the disturbance's bias term (26), so the
  // problem is smooth; the answer is checked against the plant's own sign (min_time_check).
  double sign_smoothing = 1e-3;  // m/s, rad/s
  // Wider smoothing widths solved first, each stage starting from the previous optimum: with the
  // sharp tanh of the problem itself IPOPT's steps stay short wherever a velocity crosses zero.
  std::vector<double> smoothing_continuation = {1e-2};
  bool restart_multipliers = true;  // later stages start from the multipliers too
  bool monotone_barrier = true;     // IPOPT mu_strategy monotone (else adaptive)
  double band_position = 0.2;       // m (docs/metrics.md)
  double band_angle = 0.05;         // rad
  int max_iterations = 3000;
  // Optimise the forces as shares of tau_max (better conditioned for the limited-memory Hessian
  // on most vehicles; on some IPOPT certifies the optimum only in newtons).
  bool scale_forces = true;
  double tolerance = 1e-7;             // IPOPT tol (scaled KKT error)
  double acceptable_tolerance = 1e-5;  // IPOPT acceptable_tol (15 iterations in a row)
  // Newton steps on the Lagrangian's Hessian (second differences of the shooting map) instead of
  // IPOPT's limited-memory quasi-Newton approximation.
  bool exact_hessian = true;
  bool verbose = false;
};

struct MinTimeResult {
  bool solved = false;  // IPOPT reported an optimal (or acceptable) point
  std::string status;   // IPOPT's status, as text
  double time = 0;      // s: minimum time to enter the band (end of the transit)
  // Nodes of transit then hold: t[k], state x[k] (eta, nu), force tau[k] on [t[k], t[k+1]).
  std::vector<double> t;
  std::vector<PlantState> x;
  std::vector<Vec5d> tau;
  int transit_intervals = 0;
  int iterations = 0;  // IPOPT iterations, summed over the continuation stages
  // IPOPT's final point (variables, bound multipliers, constraint multipliers): the start of
  // the next continuation stage.
  std::vector<double> primal, bound_lower, bound_upper, multipliers;
};

// A starting point for IPOPT: a trajectory of the same vehicle that reaches the band, e.g. a
// closed-loop SIL run of a controller (warm_start_from_run). Without one the solver starts from
// a straight line, on which IPOPT often stalls for the vehicles far from their slot.
struct WarmStart {
  double arrival = 0;         // s: when the trajectory is in the band for good
  std::vector<double> t;      // sample instants, increasing, covering [0, arrival + hold]
  std::vector<PlantState> x;  // true state at t
  std::vector<Vec5d> tau;     // force applied on [t[k], t[k+1])
};

// Vehicle `vehicle` of a SIL run (RunLog of sim_host/runner), arriving at `arrival`.
WarmStart warm_start_from_run(const RunLog& log, std::size_t vehicle, double arrival);

MinTimeResult solve_min_time(const Scenario& s, std::size_t vehicle, const MinTimeOptions& o,
                             const WarmStart* warm = nullptr);

// Re-simulates the result's forces on the true plant (plant_spec: sign(nu) disturbance, RK4 with
// the same substeps) and reports the largest deviations from the returned trajectory and how far
// it leaves the boxes and the band. All zero (up to rounding) for an exact answer.
struct MinTimeCheck {
  double state_defect = 0;     // max over nodes of |x_sim - x_k|_inf
  double force_excess = 0;     // max |tau| - tau_max, clipped at 0
  double velocity_excess = 0;  // max |nu| - nu_max over the re-simulated plant steps
  double state_excess = 0;     // depth / pitch box, over the re-simulated plant steps
  double band_excess = 0;      // max over the hold window: position (m) or angle (rad) outside
};
MinTimeCheck min_time_check(const Scenario& s, std::size_t vehicle, const MinTimeResult& r,
                            const MinTimeOptions& o);

}  // namespace auv::sim
