#include "sim_host/runner/sil_runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "firmware/core/math.hpp"
#include "firmware/reference/helix.hpp"
#include "sim_host/runner/rng.hpp"

namespace auv::sim {
namespace {

Vec5 to_real(const Vec5d& v) {
  return v.cast<real_t>();
}
Vec5d to_double(const Vec5& v) {
  return v.cast<double>();
}

std::uint64_t ticks(double period, double step) {
  return static_cast<std::uint64_t>(std::llround(period / step));
}

}  // namespace

ControllerConfig controller_config(const Scenario& s, std::size_t i) {
  ControllerConfig c;
  c.vehicle_index = static_cast<std::uint8_t>(i);
  if (!parse_scheme(s.scheme.c_str(), &c.scheme)) {
    throw std::runtime_error("unknown scheme " + s.scheme);
  }
  c.nominal.mass = to_real(s.mass);
  c.nominal.linear_damping = to_real(s.linear_damping);
  c.nominal.quadratic_damping = to_real(s.quadratic_damping);
  c.nominal.rigid_mass = static_cast<real_t>(s.rigid_mass);
  c.nominal.z_g = static_cast<real_t>(s.z_g);
  c.nominal.z_b = static_cast<real_t>(s.z_b);
  c.reference.radius = static_cast<real_t>(s.helix_radius);
  c.reference.angular_rate = static_cast<real_t>(s.helix_rate);
  c.reference.climb_rate = static_cast<real_t>(s.helix_climb);
  c.reference.x_centre = static_cast<real_t>(s.helix_x);
  c.reference.y_centre = static_cast<real_t>(s.helix_y);
  c.reference.z0 = static_cast<real_t>(s.helix_z0);
  c.offset = to_real(s.vehicles[i].offset);

  FormationGraph g;
  g.vehicle_count = static_cast<std::uint8_t>(s.vehicles.size());
  for (std::size_t a = 0; a < s.vehicles.size(); ++a) {
    g.offset[a] = to_real(s.vehicles[a].offset);
    for (std::size_t b = 0; b < s.vehicles.size(); ++b) {
      g.adjacency[a][b] = static_cast<real_t>(s.adjacency[a][b]);
    }
  }
  if (neighbours_of(g, static_cast<std::uint8_t>(i), &c.neighbours) != Status::kOk) {
    throw std::runtime_error("invalid formation graph for vehicle " + std::to_string(i + 1));
  }
  c.gains.kp = to_real(s.kp);
  c.gains.kv = to_real(s.kv);
  c.gains.lambda1 = to_real(s.lambda1);
  c.gains.lambda2 = to_real(s.lambda2);
  // Scheme (a) may carry its own weights ([hierarchical_dlmpc]); every other scheme uses [gains].
  const bool hier = c.scheme == Scheme::kHierarchicalDlmpc;
  c.weights.q1 = to_real(hier ? s.hier_q1 : s.q1);
  c.weights.qij = to_real(hier ? s.hier_qij : s.qij);
  c.weights.q2 = to_real(hier ? s.hier_q2 : s.q2);
  c.weights.r1 = to_real(hier ? s.hier_r1 : s.r1);
  c.weights.r2 = to_real(hier ? s.hier_r2 : s.r2);
  c.mpc.model_uncertainty = static_cast<real_t>(s.hier_model_uncertainty);
  c.mpc.velocity_margin = static_cast<real_t>(s.hier_velocity_margin);
  c.mpc.lyapunov_share = static_cast<real_t>(s.hier_lyapunov_share);
  c.observer.alpha1 = static_cast<real_t>(s.alpha1);
  c.observer.beta1 = static_cast<real_t>(s.beta1);
  c.observer.beta2 = static_cast<real_t>(s.beta2);
  c.observer.beta3 = static_cast<real_t>(s.beta3);
  if (!parse_observer_kind(s.observer_kind.c_str(), &c.observer_kind)) {
    throw std::runtime_error("unknown observer kind " + s.observer_kind);
  }
  c.leso_bandwidth = static_cast<real_t>(s.leso_bandwidth);
  c.limits.nu_max = to_real(s.nu_max);
  c.limits.tau_max = to_real(s.tau_max);
  c.limits.z_min = static_cast<real_t>(s.z_min);
  c.limits.z_max = static_cast<real_t>(s.z_max);
  c.limits.theta_max = static_cast<real_t>(s.theta_max);
  c.control_period = micros(s.control_period);
  c.nav_period = micros(s.nav_period);
  c.horizon = static_cast<std::uint8_t>(s.horizon);
  c.conventional.lambda = to_real(s.conventional.lambda);
  c.conventional.kp = to_real(s.conventional.kp);
  c.conventional.kd = to_real(s.conventional.kd);
  if (!parse_observer_kind(s.conventional.observer.c_str(), &c.conventional.observer_kind)) {
    throw std::runtime_error("unknown observer kind " + s.conventional.observer);
  }
  c.astasmc.lambda = to_real(s.astasmc.lambda);
  c.astasmc.mu = to_real(s.astasmc.mu);
  c.astasmc.alpha_init = to_real(s.astasmc.alpha_init);
  c.astasmc.alpha_min = to_real(s.astasmc.alpha_min);
  c.astasmc.alpha_max = to_real(s.astasmc.alpha_max);
  c.astasmc.v_max = to_real(s.astasmc.v_max);
  c.astasmc.omega1 = static_cast<real_t>(s.astasmc.omega1);
  c.astasmc.gamma1 = static_cast<real_t>(s.astasmc.gamma1);
  c.astasmc.epsilon = static_cast<real_t>(s.astasmc.epsilon);
  c.astasmc.leader_gain = static_cast<real_t>(s.astasmc.leader_gain);
  for (SolverSettings* m : {&c.mpc.position, &c.mpc.velocity}) {
    m->max_sqp_iterations = static_cast<std::uint16_t>(s.mpc_max_sqp_iterations);
    m->max_qp_iterations = static_cast<std::uint16_t>(s.mpc_max_qp_iterations);
    m->state_penalty = static_cast<real_t>(s.mpc_state_penalty);
  }
  c.mpc.literal_input_cost = s.mpc_input_cost == "literal";
  return c;
}

PlantSpec plant_spec(const Scenario& s, std::size_t i) {
  Rng rng(sub_seed(s.seed, 1, i));
  auto perturb = [&](const Vec5d& nominal, const Vec5d& scale) {
    Vec5d out;
    for (int k = 0; k < 5; ++k) {
      const double u =
          s.random_uncertainty > 0 ? rng.uniform(-s.random_uncertainty, s.random_uncertainty) : 0.0;
      out[k] = nominal[k] * scale[k] * (1.0 + u);
    }
    return out;
  };
  PlantSpec p;
  const double g = 9.81;
  const double w = s.rigid_mass * g;  // neutrally buoyant: W = B
  p.model =
      make_model<double>(perturb(s.mass, s.mass_scale), perturb(s.linear_damping, s.linear_scale),
                         perturb(s.quadratic_damping, s.quadratic_scale),
                         s.restoring_moment ? (s.z_g * w - s.z_b * w) : 0.0);
  p.disturbance = s.disturbance;
  p.tau_max = s.tau_max;
  p.current = s.current;
  return p;
}

RunLog run_sil(const Scenario& s, const RunOptions& options) {
  const std::size_t n = s.vehicles.size();
  const Model5d nominal = make_model<double>(s.mass, s.linear_damping, s.quadratic_damping, 0.0);

  std::vector<Plant> plants;
  std::vector<FormationController> controllers(n);
  std::vector<Rng> nav_rng;
  for (std::size_t i = 0; i < n; ++i) {
    PlantState x0;
    x0.eta = s.vehicles[i].eta0;
    x0.nu = s.vehicles[i].nu0;
    plants.emplace_back(plant_spec(s, i), x0);
    const ControllerConfig cfg = controller_config(s, i);
    const Status st = controllers[i].configure(cfg);
    if (st != Status::kOk) {
      const ObserverCheck oc = check(observer_settings(cfg));
      throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                               ": controller rejected its configuration: " + to_string(st) +
                               (oc != ObserverCheck::kOk ? std::string(": ") + to_string(oc) : ""));
    }
    nav_rng.emplace_back(sub_seed(s.seed, 2, i));
  }

  const std::uint64_t nav_every = ticks(s.nav_period, s.plant_step);
  const std::uint64_t ctrl_every = ticks(s.control_period, s.plant_step);
  const std::uint64_t total = ticks(s.duration, s.plant_step);

  HelixParams ref;
  ref.radius = static_cast<real_t>(s.helix_radius);
  ref.angular_rate = static_cast<real_t>(s.helix_rate);
  ref.climb_rate = static_cast<real_t>(s.helix_climb);
  ref.x_centre = static_cast<real_t>(s.helix_x);
  ref.y_centre = static_cast<real_t>(s.helix_y);
  ref.z0 = static_cast<real_t>(s.helix_z0);

  RunLog log;
  log.nu_max = s.nu_max;
  log.tau_max = s.tau_max;
  log.z_min = s.z_min;
  log.z_max = s.z_max;
  log.theta_max = s.theta_max;
  log.t.reserve(total / ctrl_every + 1);
  log.steps.reserve(total / ctrl_every + 1);

  std::vector<Vec5d> tau_hold(n, Vec5d::Zero());
  std::vector<TrajectoryBroadcast> outbox(n);
  std::vector<bool> outbox_valid(n, false);
  const bool tty_progress = options.progress;
  int last_percent = -1;
  bool printed_progress = false;
  const auto wall_start = std::chrono::steady_clock::now();

  for (std::uint64_t k = 0; k <= total; ++k) {
    const double t = static_cast<double>(k) * s.plant_step;
    const time_us t_us = micros(t);

    if (k % nav_every == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        NavSolution nav;
        nav.stamp = t_us;
        const PlantState& x = plants[i].state();
        Vec5d eta = x.eta, nu = x.nu;
        for (int a = 0; a < 5; ++a) {
          if (s.eta_noise[a] > 0) eta[a] += s.eta_noise[a] * nav_rng[i].normal();
          if (s.nu_noise[a] > 0) nu[a] += s.nu_noise[a] * nav_rng[i].normal();
        }
        eta[kPsi] = std::remainder(eta[kPsi], 2.0 * M_PI);
        nav.eta = to_real(eta);
        nav.nu = to_real(nu);
        controllers[i].on_nav(nav);
      }
    }

    if (k % ctrl_every == 0) {
      // Deliver last step's broadcasts, then every vehicle computes on the same information.
      for (std::size_t i = 0; i < n; ++i) {
        if (!outbox_valid[i]) continue;
        for (std::size_t j = 0; j < n; ++j) {
          if (s.adjacency[j][i] > 0) controllers[j].on_trajectory(outbox[i]);
        }
      }
      std::vector<VehicleSample> row(n);
      const ReferenceSample r = helix_reference(ref, static_cast<real_t>(t));
      for (std::size_t i = 0; i < n; ++i) {
        ControlOutput out;
        if (options.on_controller_step_begin) {
          options.on_controller_step_begin(i, controllers[i], t_us);
        }
        const Status st = controllers[i].step(t_us, &out);
        if (options.on_controller_step) options.on_controller_step(i, controllers[i]);
        if (st != Status::kOk) {
          out.command.tau = Vec5::Zero();  // no command: thrusters idle
          out.diag.status = st;
        } else {
          outbox[i] = out.plan;
          outbox_valid[i] = true;
        }
        tau_hold[i] = to_double(out.command.tau);
        const Vec5d tau_applied = plants[i].saturate(tau_hold[i]);
        controllers[i].on_applied_force(to_real(tau_applied));

        VehicleSample& v = row[i];
        const PlantState& x = plants[i].state();
        v.eta = x.eta;
        v.nu = x.nu;
        v.tau_cmd = tau_hold[i];
        v.tau_applied = tau_applied;
        v.eta_ref = to_double(r.eta) + s.vehicles[i].offset;
        v.eta_error = x.eta - v.eta_ref;
        v.eta_error[kTheta] = std::remainder(v.eta_error[kTheta], 2.0 * M_PI);
        v.eta_error[kPsi] = std::remainder(v.eta_error[kPsi], 2.0 * M_PI);
        v.position_error = v.eta_error.head<3>().norm();
        v.tau_d_true = plants[i].lumped_disturbance(nominal, t, tau_applied);
        v.diag = out.diag;
      }
      log.t.push_back(t);
      log.steps.push_back(std::move(row));
      if (options.on_step) options.on_step(log);
      // The progress line appears only once the run has taken longer than a second.
      if (tty_progress && (printed_progress || std::chrono::steady_clock::now() - wall_start >
                                                   std::chrono::seconds(1))) {
        printed_progress = true;
        const int percent =
            static_cast<int>(100.0 * static_cast<double>(k) / static_cast<double>(total));
        if (percent != last_percent) {
          std::fprintf(stderr, "\r  simulating %-12s t = %6.1f / %.0f s  [%3d%%]", s.name.c_str(),
                       t, s.duration, percent);
          last_percent = percent;
        }
      }
    }
    if (k == total) break;
    for (std::size_t i = 0; i < n; ++i) plants[i].step(t, s.plant_step, tau_hold[i]);
  }
  if (printed_progress) std::fprintf(stderr, "\r%78s\r", "");
  return log;
}

}  // namespace auv::sim
