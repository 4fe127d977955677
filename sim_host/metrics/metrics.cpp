#include "sim_host/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace auv::sim {
namespace {

// An absent vehicle ([[fleet_event]]) is not held to the band.
bool within(const VehicleSample& v, const MetricThresholds& th) {
  if (!v.present) return true;
  return v.position_error <= th.position && std::fabs(v.eta_error[3]) <= th.angle &&
         std::fabs(v.eta_error[4]) <= th.angle;
}

std::string num(double v, const char* fmt = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// A commanded Lyapunov rate within its bound up to the rounding of the controller's scalar:
// the bound is met by the solver's constraint, so only rounding separates the two.
bool lyapunov_rate_met(real_t rate, real_t bound) {
  const double tol = sizeof(real_t) == 8 ? 1e-9 : 1e-4;
  const double b = static_cast<double>(bound);
  return static_cast<double>(rate) <= b + tol * (1.0 + std::fabs(b));
}

std::string time_or_never(double t) {
  return t < 0 ? "never" : num(t, "%.1f s");
}

}  // namespace

Summary summarize(const RunLog& log, const MetricThresholds& th) {
  Summary s;
  s.thresholds = th;
  const std::size_t steps = log.t.size();
  if (steps == 0) return s;
  const std::size_t n = log.steps[0].size();
  s.vehicles = n;
  s.duration = log.t.back();
  const double h = steps > 1 ? log.t[1] - log.t[0] : 0.0;

  // Convergence: the first instant after which the band holds for the rest of the run.
  // Walk backwards and remember the earliest instant of the final unbroken run.
  s.vehicle_convergence_time.assign(n, -1);
  std::vector<bool> still_ok(n, true);
  bool all_ok = true;
  for (std::size_t k = steps; k-- > 0;) {
    bool all_in = true;
    for (std::size_t i = 0; i < n; ++i) {
      const bool in = within(log.steps[k][i], th);
      if (still_ok[i] && in) s.vehicle_convergence_time[i] = log.t[k];
      if (!in) still_ok[i] = false;
      all_in = all_in && in;
    }
    if (all_ok && all_in) s.convergence_time = log.t[k];
    if (!all_in) all_ok = false;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!within(log.steps[steps - 1][i], th)) s.vehicle_convergence_time[i] = -1;
  }
  {
    bool last_in = true;
    for (std::size_t i = 0; i < n; ++i) last_in = last_in && within(log.steps[steps - 1][i], th);
    if (!last_in) s.convergence_time = -1;
  }

  double sum_sq = 0, tracked_sum = 0;
  std::size_t tracked_count = 0, present_count = 0;
  for (std::size_t k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const VehicleSample& v = log.steps[k][i];
      if (!v.present) continue;  // out of the fleet: stopped, its commands discarded
      ++present_count;
      sum_sq += v.position_error * v.position_error;
      if (log.t[k] >= th.steady_from) {
        s.steady_max_error = std::max(s.steady_max_error, v.position_error);
        if (i == th.tracked_vehicle) {
          tracked_sum += v.position_error;
          ++tracked_count;
        }
      }
      for (int a = 0; a < 5; ++a) {
        s.max_abs_tau[a] = std::max(s.max_abs_tau[a], std::fabs(v.tau_cmd[a]));
        s.max_abs_nu[a] = std::max(s.max_abs_nu[a], std::fabs(v.nu[a]));
        if (std::fabs(v.tau_cmd[a]) > log.tau_max[a] * (1 + 1e-9)) ++s.force_violations;
        if (std::fabs(v.nu[a]) > log.nu_max[a] * (1 + 1e-9)) ++s.velocity_violations;
      }
      if (v.eta[2] < log.z_min || v.eta[2] > log.z_max || std::fabs(v.eta[3]) > log.theta_max) {
        ++s.state_violations;
      }
      if (v.diag.status == Status::kNotReady || v.diag.status == Status::kNonFinite) {
        ++s.controller_faults;
      }
      if (v.diag.scheme == Scheme::kHierarchicalDlmpc && v.diag.status == Status::kOk) {
        ++s.lyapunov_checked;
        if (v.diag.mpc_fallback || !lyapunov_rate_met(v.diag.v_p_rate_cmd, v.diag.v_p_rate_bound) ||
            !lyapunov_rate_met(v.diag.v_v_rate_cmd, v.diag.v_v_rate_bound)) {
          ++s.lyapunov_violations;
        }
      }
      s.control_energy += v.tau_applied.squaredNorm() * h;
      if (k + 1 < steps) {
        s.total_variation += (log.steps[k + 1][i].tau_applied - v.tau_applied).cwiseAbs().sum();
      }
    }
  }
  if (present_count > 0) {
    s.rms_position_error = std::sqrt(sum_sq / static_cast<double>(present_count));
  }
  const PlantRateBoxes& b = log.plant_rate;
  s.force_time_outside = static_cast<double>(b.force_steps) * b.step;
  s.velocity_time_outside = static_cast<double>(b.velocity_steps) * b.step;
  s.state_time_outside = static_cast<double>(b.state_steps) * b.step;
  s.force_excess = b.force_excess;
  s.velocity_excess = b.velocity_excess;
  for (int a = 0; a < 5; ++a) {
    if (log.nu_max[a] > 0) {
      s.velocity_excess_share =
          std::max(s.velocity_excess_share, b.velocity_excess[a] / log.nu_max[a]);
    }
  }
  s.depth_excess = b.depth_excess;
  s.pitch_excess = b.pitch_excess;
  if (tracked_count > 0) s.tracked_mean_error = tracked_sum / static_cast<double>(tracked_count);
  return s;
}

std::string format_summary(const Summary& s, const std::string& title) {
  std::ostringstream o;
  const MetricThresholds& th = s.thresholds;
  o << title << "\n";
  o << "  convergence time      " << time_or_never(s.convergence_time)
    << "   (first t after which max_i |p_i - p_ir| <= " << th.position
    << " m and |theta~|, |psi~| <= " << th.angle << " rad for the rest of the run)\n";
  o << "  per vehicle           ";
  for (std::size_t i = 0; i < s.vehicle_convergence_time.size(); ++i) {
    o << (i ? ", " : "") << "AUV" << (i + 1) << " " << time_or_never(s.vehicle_convergence_time[i]);
  }
  o << "\n";
  if (s.tracked_mean_error >= 0) {
    o << "  AUV" << (th.tracked_vehicle + 1) << " mean error      "
      << num(s.tracked_mean_error, "%.4g m")
      << "   (mean of |p_3 - p_3r| over t >= " << th.steady_from << " s)\n";
  }
  o << "  RMS position error    " << num(s.rms_position_error, "%.4f m")
    << "   (sqrt of the mean of |p_i - p_ir|^2 over all vehicles, whole run)\n";
  o << "  max steady error      " << num(s.steady_max_error, "%.4g m")
    << "   (max_i |p_i - p_ir| over t >= " << th.steady_from << " s)\n";
  o << "  max |tau| per axis    ";
  for (int a = 0; a < 5; ++a) o << (a ? ", " : "") << num(s.max_abs_tau[a], "%.1f");
  o << "   (N, N, N, N m, N m; commanded)\n";
  o << "  max |nu| per axis     ";
  for (int a = 0; a < 5; ++a) o << (a ? ", " : "") << num(s.max_abs_nu[a], "%.3f");
  o << "   (m/s, m/s, m/s, rad/s, rad/s; true state)\n";
  o << "  control energy        " << num(s.control_energy, "%.4g")
    << " N^2 s   (sum_i int |tau_i|^2 dt)\n";
  o << "  total variation       " << num(s.total_variation, "%.4g")
    << " N   (sum_i sum_k |tau_i(k+1) - tau_i(k)|_1)\n";
  o << "  violations            force " << s.force_violations << ", velocity "
    << s.velocity_violations << ", state box " << s.state_violations << ", controller faults "
    << s.controller_faults << "   (counted per step, vehicle and axis)\n";
  o << "  at the plant rate     time outside: force " << num(s.force_time_outside, "%.2f")
    << " s, velocity " << num(s.velocity_time_outside, "%.2f") << " s, state box "
    << num(s.state_time_outside, "%.2f") << " s; largest excess: force "
    << num(s.force_excess, "%.3g") << ", velocity " << num(100 * s.velocity_excess_share, "%.3g")
    << " % of the box, depth " << num(s.depth_excess, "%.3g") << " m, pitch "
    << num(s.pitch_excess, "%.3g") << " rad   (every plant step, summed over vehicles and axes)\n";
  if (s.lyapunov_checked > 0) {
    o << "  Lyapunov (16'), (23') not met at " << s.lyapunov_violations << " of "
      << s.lyapunov_checked << " (step, vehicle)\n";
  }
  return o.str();
}

std::string summary_json(const Summary& s, const std::string& scenario, const std::string& scheme,
                         std::uint64_t seed, const std::string& overrides) {
  std::ostringstream o;
  auto vec = [&](const Vec5d& v) {
    std::string r = "[";
    for (int a = 0; a < 5; ++a) r += (a ? ", " : "") + num(v[a], "%.9g");
    return r + "]";
  };
  o << "{\n";
  o << "  \"scenario\": \"" << scenario << "\",\n";
  o << "  \"scheme\": \"" << scheme << "\",\n";
  o << "  \"seed\": " << seed << ",\n";
  o << "  \"overrides\": \"" << overrides << "\",\n";
  o << "  \"vehicles\": " << s.vehicles << ",\n";
  o << "  \"duration_s\": " << num(s.duration, "%.9g") << ",\n";
  o << "  \"convergence_time_s\": "
    << (s.convergence_time < 0 ? "null" : num(s.convergence_time, "%.9g")) << ",\n";
  o << "  \"vehicle_convergence_time_s\": [";
  for (std::size_t i = 0; i < s.vehicle_convergence_time.size(); ++i) {
    const double t = s.vehicle_convergence_time[i];
    o << (i ? ", " : "") << (t < 0 ? "null" : num(t, "%.9g"));
  }
  o << "],\n";
  if (!s.vehicle_limit_time.empty()) {
    o << "  \"vehicle_limit_time_s\": [";
    for (std::size_t i = 0; i < s.vehicle_limit_time.size(); ++i) {
      const double t = s.vehicle_limit_time[i];
      o << (i ? ", " : "") << (std::isnan(t) ? "null" : num(t, "%.9g"));
    }
    o << "],\n";
  }
  o << "  \"tracked_vehicle\": " << (s.thresholds.tracked_vehicle + 1) << ",\n";
  o << "  \"tracked_mean_error_m\": "
    << (s.tracked_mean_error < 0 ? "null" : num(s.tracked_mean_error, "%.9g")) << ",\n";
  o << "  \"rms_position_error_m\": " << num(s.rms_position_error, "%.9g") << ",\n";
  o << "  \"steady_max_error_m\": " << num(s.steady_max_error, "%.9g") << ",\n";
  o << "  \"max_abs_tau\": " << vec(s.max_abs_tau) << ",\n";
  o << "  \"max_abs_nu\": " << vec(s.max_abs_nu) << ",\n";
  o << "  \"control_energy_N2s\": " << num(s.control_energy, "%.9g") << ",\n";
  o << "  \"total_variation_N\": " << num(s.total_variation, "%.9g") << ",\n";
  o << "  \"force_violations\": " << s.force_violations << ",\n";
  o << "  \"velocity_violations\": " << s.velocity_violations << ",\n";
  o << "  \"state_violations\": " << s.state_violations << ",\n";
  o << "  \"controller_faults\": " << s.controller_faults << ",\n";
  o << "  \"force_time_outside_s\": " << num(s.force_time_outside, "%.9g") << ",\n";
  o << "  \"velocity_time_outside_s\": " << num(s.velocity_time_outside, "%.9g") << ",\n";
  o << "  \"state_time_outside_s\": " << num(s.state_time_outside, "%.9g") << ",\n";
  o << "  \"force_excess\": " << num(s.force_excess, "%.9g") << ",\n";
  o << "  \"velocity_excess\": " << vec(s.velocity_excess) << ",\n";
  o << "  \"velocity_excess_share\": " << num(s.velocity_excess_share, "%.9g") << ",\n";
  o << "  \"depth_excess_m\": " << num(s.depth_excess, "%.9g") << ",\n";
  o << "  \"pitch_excess_rad\": " << num(s.pitch_excess, "%.9g") << ",\n";
  o << "  \"lyapunov_checked\": " << s.lyapunov_checked << ",\n";
  o << "  \"lyapunov_violations\": " << s.lyapunov_violations << "\n";
  o << "}\n";
  return o.str();
}

}  // namespace auv::sim
