// Performance metrics of one SIL run. Definitions in docs/metrics.md; every printed figure is
// printed with its definition.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {

struct MetricThresholds {
  double position = 0.2;            // m: max_i |p_i - p_ir| band for convergence
  double angle = 0.05;              // rad: |theta_i - theta_ir|, |psi_i - psi_ir| band
  double steady_from = 130;         // s: start of the steady window (Table 3: "after 130 s")
  std::size_t tracked_vehicle = 2;  // 0-based: AUV 3
};

struct Summary {
  std::size_t vehicles = 0;
  double duration = 0;
  double convergence_time = -1;                  // s; < 0: never converged
  std::vector<double> vehicle_convergence_time;  // per vehicle, same rule on its own errors
  // Per vehicle, the in-box limit of the scenario (sim_host/compare/in_box_limit.hpp), NaN where
  // it is not known; empty when no limit file was consulted. Not computed from the run: the
  // comparison fills it so the summary carries both sides of the ratio.
  std::vector<double> vehicle_limit_time;
  double tracked_mean_error = -1;     // mean of e_3 over t >= steady_from (m); < 0: no AUV 3
  double rms_position_error = 0;      // sqrt(mean_i,t e_i^2) over the whole run (m)
  double steady_max_error = 0;        // max_i,t e_i over t >= steady_from (m)
  Vec5d max_abs_tau = Vec5d::Zero();  // over vehicles and time, commanded
  Vec5d max_abs_nu = Vec5d::Zero();   // over vehicles and time, true state
  double control_energy = 0;          // sum_i int |tau_i|^2 dt (N^2 s)
  double total_variation = 0;         // sum_i sum_k |tau_i(k+1) - tau_i(k)|_1 (N)
  long force_violations = 0;          // (step, vehicle, axis) with |tau_cmd| > tau_max
  long velocity_violations = 0;       // (step, vehicle, axis) with |nu| > nu_max
  long state_violations = 0;          // (step, vehicle) outside the depth or pitch box
  long controller_faults = 0;         // steps where the controller returned no command
  // The same boxes at the plant's rate (docs/metrics.md, "Constraints at the plant rate"):
  // time outside summed over vehicles (and axes), and the largest excess.
  double force_time_outside = 0;          // s, (plant step, vehicle, axis) with |tau_cmd| > tau_max
  double velocity_time_outside = 0;       // s, (plant step, vehicle, axis) with |nu| > nu_max
  double state_time_outside = 0;          // s, (plant step, vehicle) outside the depth or pitch box
  double force_excess = 0;                // N or N m, largest |tau_cmd| - tau_max
  Vec5d velocity_excess = Vec5d::Zero();  // per axis, largest |nu| - nu_max
  double velocity_excess_share = 0;       // max over axes of (|nu| - nu_max) / nu_max
  double depth_excess = 0, pitch_excess = 0;  // m, rad: largest distance outside the state box
  // Scheme (a)'s Lyapunov constraints (16'), (23'): (step, vehicle) at which the controller
  // reported them, and those at which the commanded rate exceeded its bound (beyond rounding)
  // or a layer fell back to the backstepping laws. Both 0 for the other schemes.
  long lyapunov_checked = 0;
  long lyapunov_violations = 0;
  MetricThresholds thresholds;
};

Summary summarize(const RunLog& log, const MetricThresholds& th = {});

// Human-readable summary, each figure with its definition.
std::string format_summary(const Summary& s, const std::string& title);
// Machine-readable summary (JSON, fixed formatting: identical runs give identical bytes), with
// the run's seed and the command-line overrides it ran with ("--duration 20 --seed 7", or "").
std::string summary_json(const Summary& s, const std::string& scenario, const std::string& scheme,
                         std::uint64_t seed, const std::string& overrides);

}  // namespace auv::sim
