#include "firmware/control/formation_controller.hpp"

#include "firmware/control/backstepping.hpp"
#include "firmware/control/slot_reference.hpp"
#include "firmware/core/math.hpp"
#include "firmware/reference/path.hpp"

namespace auv {

#if !defined(AUV_REAL_FLOAT)
// Static memory of one vehicle's controller, all solver workspaces included: 64 KiB, plus the
// reference route's segment table (kMaxPathSegments segments) and the formation changes that its
// configuration carries (and the initial relative offsets the changes blend from).
static_assert(sizeof(FormationController) <=
                  64 * 1024 + sizeof(RoutePath) + 2 * sizeof(OffsetSchedule),
              "controller exceeds 64 KiB plus its route table and formation changes");
#endif

namespace {

// Whether a scheme's law uses the observer's tau_d_hat (ASTASMC does not: its diagnostics
// report zero as the estimate used).
bool uses_disturbance_estimate(Scheme s) {
  return s != Scheme::kAstasmc;
}

}  // namespace

Status FormationController::configure(const ControllerConfig& config) {
  const Status s = validate(config);
  if (s != Status::kOk) return s;
  if (!scheme_compiled(config.scheme)) return Status::kUnsupported;
  // A reference the laws cannot differentiate (0/0 in the tangent angles) is refused here.
  if (validate(config.reference, path_limits(config.limits)) != PathStatus::kOk) {
    return Status::kInvalidArgument;
  }
  if (validate(config.offset_changes, config.offset, config.neighbours.relative,
               config.neighbours.count, offset_bounds(config.limits)) != ScheduleStatus::kOk) {
    return Status::kInvalidArgument;
  }
  // The DLMPCs' memory is sized at compile time for the default horizon.
  if ((config.scheme == Scheme::kHierarchicalDlmpc ||
       config.scheme == Scheme::kConventionalDlmpc) &&
      config.horizon != kDefaultHorizon) {
    return Status::kCapacity;
  }
  configured_ = false;
  config_ = config;
  relative0_ = config.neighbours.relative;
  configured_mpc_ = config.mpc;
  model_ = nominal_model(config.nominal);
  const ObserverSettings primary = observer_settings(config);
  ControllerConfig fallback_config = config;
  fallback_config.scheme = Scheme::kBackstepping;
  const ObserverSettings fallback = observer_settings(fallback_config);
  // observer_settings() differs between schemes only in the kind.
  fallback_shares_observer_ = fallback.kind == primary.kind;
  if (observer_.configure(primary, model_) != ObserverCheck::kOk ||
      fallback_observer_.configure(fallback, model_) != ObserverCheck::kOk) {
    return Status::kInvalidArgument;
  }
  switch (config.scheme) {
    case Scheme::kBackstepping:
      scheme_state_.emplace<std::monostate>();
      break;
    case Scheme::kHierarchicalDlmpc:
      (void)scheme_emplace<Dlmpc>();
      break;
    case Scheme::kConventionalDlmpc:
      (void)scheme_emplace<ConvDlmpc>();
      break;
    case Scheme::kAstasmc:
      if (AstasmcLaw* a = scheme_emplace<AstasmcLaw>()) {
        const Status sa = a->configure(config.astasmc, model_, config.limits.tau_max,
                                       seconds(config.control_period));
        if (sa != Status::kOk) return sa;
      }
      break;
  }
  configured_ = true;
  reset();
  return Status::kOk;
}

void FormationController::reset() {
  have_nav_ = false;
  nav_ = NavSolution{};
  applied_tau_ = Vec5::Zero();
  observer_.reset();  // the next navigation sample re-initialises it
  fallback_observer_.reset();
  for (std::size_t k = 0; k < kMaxNeighbours; ++k) have_neighbour_plan_[k] = false;
  if (AstasmcLaw* a = scheme_if<AstasmcLaw>()) a->reset();
  if (Dlmpc* d = scheme_if<Dlmpc>()) d->reset();
  if (ConvDlmpc* c = scheme_if<ConvDlmpc>()) c->reset();
}

Status FormationController::on_nav(const NavSolution& nav) {
  if (!configured_) return Status::kNotReady;
  if (!all_finite(nav.eta) || !all_finite(nav.nu)) return Status::kNonFinite;
  if (std::fabs(nav.eta[kTheta]) >= R(1.5)) return Status::kSingular;
  nav_ = nav;
  have_nav_ = true;
  // Initialises on the first sample, re-initialises itself after a navigation gap.
  observer_.update(nav, applied_tau_);
  if (!fallback_shares_observer_) fallback_observer_.update(nav, applied_tau_);
  return Status::kOk;
}

void FormationController::set_solver_caps(std::uint16_t caps) {
  auto cap = [caps](std::uint16_t configured) {
    return caps == 0 || configured < caps ? configured : caps;
  };
  SolverSettings* layers[] = {&config_.mpc.position, &config_.mpc.velocity};
  const SolverSettings* given[] = {&configured_mpc_.position, &configured_mpc_.velocity};
  for (int k = 0; k < 2; ++k) {
    layers[k]->max_sqp_iterations = cap(given[k]->max_sqp_iterations);
    layers[k]->max_qp_iterations = cap(given[k]->max_qp_iterations);
  }
}

Status FormationController::on_trajectory(const TrajectoryBroadcast& b) {
  if (!configured_) return Status::kNotReady;
  if (b.length == 0 || b.length > kMaxHorizon + 1) return Status::kInvalidArgument;
  for (std::uint8_t k = 0; k < config_.neighbours.count; ++k) {
    if (config_.neighbours.index[k] != b.vehicle_index) continue;
    for (std::uint8_t n = 0; n < b.length; ++n) {
      if (!all_finite(b.eta[n])) return Status::kNonFinite;
    }
    neighbour_plan_[k] = b;
    have_neighbour_plan_[k] = true;
    return Status::kOk;
  }
  return Status::kInvalidArgument;
}

Status FormationController::replace_mission(const ReferencePath& path,
                                            const OffsetSchedule& changes) {
  if (!configured_) return Status::kNotReady;
  if (validate(path, path_limits(config_.limits)) != PathStatus::kOk ||
      validate(changes, config_.offset, relative0_, config_.neighbours.count,
               offset_bounds(config_.limits)) != ScheduleStatus::kOk) {
    return Status::kInvalidArgument;
  }
  config_.reference = path;
  config_.offset_changes = changes;
  config_.neighbours.relative = relative0_;  // the next step blends from here
  return Status::kOk;
}

// Relative offsets d_ij at t while a formation change blends them (held over the horizon).
void FormationController::update_relative_offsets(time_us t) {
  if (config_.offset_changes.count == 0) return;
  for (std::uint8_t k = 0; k < config_.neighbours.count && k < kMaxNeighbours; ++k) {
    config_.neighbours.relative[k] =
        relative_at(config_.offset_changes, relative0_[k], k, seconds(t));
  }
}

Status FormationController::step(time_us t, ControlOutput* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  if (!configured_ || !have_nav_) return Status::kNotReady;
  update_relative_offsets(t);
  out->diag = StepDiagnostics{};
  Status s = Status::kNotReady;
  switch (config_.scheme) {
    case Scheme::kBackstepping:
      s = step_backstepping(t, observer_, out);
      break;
    case Scheme::kHierarchicalDlmpc:
      if constexpr (scheme_compiled(Scheme::kHierarchicalDlmpc)) {
        s = step_hierarchical_dlmpc(t, out);
      }
      break;
    case Scheme::kConventionalDlmpc:
      if constexpr (scheme_compiled(Scheme::kConventionalDlmpc)) {
        s = step_conventional_dlmpc(t, out);
      }
      break;
    case Scheme::kAstasmc:
      if constexpr (scheme_compiled(Scheme::kAstasmc)) s = step_astasmc(t, out);
      break;
  }
  if (s != Status::kOk) return s;
  const bool fell_back = out->diag.mpc_fallback;
  fill_common_diagnostics(config_.scheme, fell_back || uses_disturbance_estimate(config_.scheme),
                          fell_back ? fallback_observer() : observer_, &out->diag);
  return Status::kOk;
}

Status FormationController::step_fallback(time_us t, ControlOutput* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  if (!configured_ || !have_nav_) return Status::kNotReady;
  out->diag = StepDiagnostics{};
  const DisturbanceObserver& obs = fallback_observer();
  const Status s = step_backstepping(t, obs, out);
  if (s != Status::kOk) return s;
  fill_common_diagnostics(Scheme::kBackstepping, true, obs, &out->diag);
  return Status::kOk;
}

void FormationController::fill_common_diagnostics(Scheme scheme, bool uses_estimate,
                                                  const DisturbanceObserver& obs,
                                                  StepDiagnostics* d) const {
  d->scheme = scheme;
  d->d_hat = obs.d_hat();
  d->tau_disturbance = uses_estimate ? obs.tau_d_hat() : Vec5::Zero();
}

// The bounded laws (14) + (21) with the estimate of `obs`. Fills the scheme-specific
// diagnostics; step() / step_fallback() add the common ones.
Status FormationController::step_backstepping(time_us t, const DisturbanceObserver& obs,
                                              ControlOutput* out) {
  const ReferenceSample ref = slot_reference(config_, seconds(t));
  const Vec5 eta_ir = ref.eta + config_.offset;
  const Vec5& eta = nav_.eta;
  const Vec5& nu = nav_.nu;
  const Vec5 e = pose_error(eta, eta_ir);
  const Vec5 eta_dot = kinematics_J(eta) * nu;
  const BacksteppingGains& g = config_.gains;

  const VirtualVelocity vv =
      position_virtual_law(eta, eta_dot, e, ref.eta_dot, ref.eta_ddot, g.kp, config_.limits.nu_max);
  const Vec5 tau_d_hat = obs.tau_d_hat();
  const VirtualForce vf =
      velocity_virtual_law(model_, nu, vv.nu, vv.nu_dot, tau_d_hat, g.kv, config_.limits.tau_max);
  const Vec5 ve = nu - vv.nu;

  StepDiagnostics& d = out->diag;
  d.eta_error = e;
  d.nu_desired = vv.nu;
  d.v_p = lyapunov_position(e, g.lambda1);
  d.v_v = lyapunov_velocity(ve, g.lambda2, d.v_p);
  d.v_p_rate_cmd = lyapunov_position_rate(eta, e, vv.nu, ref.eta_dot, g.lambda1);
  d.v_p_rate_bound = -vv.scale * e.dot(g.lambda1.cwiseProduct(g.kp.cwiseProduct(e)));
  d.v_v_rate_cmd =
      lyapunov_velocity_rate_part(model_, nu, ve, vv.nu_dot, tau_d_hat, vf.tau, g.lambda2);
  d.v_v_rate_bound = -vf.scale * ve.dot(g.lambda2.cwiseProduct(g.kv.cwiseProduct(ve)));
  d.nu_scale = vv.scale;
  d.tau_scale = vf.scale;
  d.status = (vv.ff_fits && vf.ff_fits) ? Status::kOk : Status::kInvalidArgument;

  out->command.stamp = t;
  out->command.tau = vf.tau;
  rollout_kinematics(t, vv.nu, &out->plan);
  return Status::kOk;
}

// Scheme (c). Neighbours' states come from their last broadcasts (one control step old): the
// broadcast sample nearest to t and its forward difference (see neighbour_state()).
Status FormationController::step_astasmc(time_us t, ControlOutput* out) {
  const ReferenceSample ref = slot_reference(config_, seconds(t));
  std::array<NeighbourState, kMaxNeighbours> nb{};
  for (std::uint8_t k = 0; k < config_.neighbours.count; ++k) {
    if (have_neighbour_plan_[k]) nb[k] = neighbour_state(neighbour_plan_[k], t);
  }
  AstasmcInput in;
  in.eta = nav_.eta;
  in.nu = nav_.nu;
  in.eta_ir = ref.eta + config_.offset;
  in.eta_r_dot = ref.eta_dot;
  in.eta_r_ddot = ref.eta_ddot;
  in.neighbours = &config_.neighbours;
  in.neighbour = nb.data();
  in.neighbour_valid = have_neighbour_plan_.data();
  AstasmcOutput a;
  AstasmcLaw* law = scheme_if<AstasmcLaw>();
  if (law == nullptr) return Status::kNotReady;
  const Status st = law->step(in, &a);
  if (st != Status::kOk) return st;

  // (d_hat is still reported, for Figure 4; ASTASMC does not use it.)
  StepDiagnostics& d = out->diag;
  d.eta_error = pose_error(nav_.eta, in.eta_ir);
  // The velocity the law asks for one step ahead (ASTASMC has no velocity layer).
  d.nu_desired = nav_.nu + seconds(config_.control_period) * a.nu_dot_cmd;
  d.v_p = lyapunov_position(d.eta_error, config_.gains.lambda1);
  d.tau_scale = a.saturated ? R(0) : R(1);
  d.status = Status::kOk;

  out->command.stamp = t;
  out->command.tau = a.tau;
  // Broadcast the current pose and the measured velocity held over the horizon: the
  // neighbours' sliding surfaces need the present state, not a plan.
  rollout_kinematics(t, nav_.nu, &out->plan);
  return Status::kOk;
}

// Algorithm 1: position layer, its velocity plan to the velocity layer, first force out, the
// predicted pose trajectory to the neighbours. A numerical failure of either layer falls back
// to the bounded backstepping laws for this step.
Status FormationController::step_hierarchical_dlmpc(time_us t, ControlOutput* out) {
  const MpcInput in = mpc_input(t);
  Dlmpc::Output r;
  Dlmpc* dlmpc = scheme_if<Dlmpc>();
  if (dlmpc == nullptr) return Status::kNotReady;
  const Status s = dlmpc->step(config_, model_, in, &r);
  if (s != Status::kOk) return mpc_fallback(t, r.position, r.velocity, out);
  StepDiagnostics& d = out->diag;
  d.eta_error = r.eta_error;
  d.nu_desired = r.nu_d;
  d.v_p = r.v_p;
  d.v_v = r.v_v;
  d.v_p_rate_cmd = r.v_p_rate_cmd;
  d.v_p_rate_bound = r.v_p_rate_bound;
  d.v_v_rate_cmd = r.v_v_rate_cmd;
  d.v_v_rate_bound = r.v_v_rate_bound;
  d.nu_scale = r.nu_scale;
  d.tau_scale = r.tau_scale;
  d.iterations = static_cast<std::uint16_t>(r.position.qp_iterations + r.velocity.qp_iterations);
  d.solver_status = static_cast<std::uint8_t>(static_cast<unsigned>(r.position.status) |
                                              (static_cast<unsigned>(r.velocity.status) << 4));
  d.mpc_position = r.position;
  d.mpc_velocity = r.velocity;
  d.status = Status::kOk;

  out->command.stamp = t;
  out->command.tau = r.tau;
  publish_plan(t, r.eta_plan, &out->plan);
  return Status::kOk;
}

// What either MPC scheme reads this step.
MpcInput FormationController::mpc_input(time_us t) const {
  MpcInput in;
  in.t = t;
  in.eta = nav_.eta;
  in.nu = nav_.nu;
  in.tau_d_hat = disturbance_estimate();
  in.neighbour_plan = &neighbour_plan_;
  in.have_neighbour_plan = &have_neighbour_plan_;
  return in;
}

// A numerical failure of an MPC layer: the fallback laws command this step, and the
// diagnostics say which scheme failed and with what solver statistics.
Status FormationController::mpc_fallback(time_us t, const SolverStats& position,
                                         const SolverStats& velocity, ControlOutput* out) {
  out->diag = StepDiagnostics{};
  const Status fb = step_backstepping(t, fallback_observer(), out);
  out->diag.mpc_fallback = true;
  out->diag.mpc_position = position;
  out->diag.mpc_velocity = velocity;
  out->diag.solver_status = static_cast<std::uint8_t>(SolverStatus::kNumericalFailure);
  return fb;
}

// An MPC's predicted poses, eta(t + k h) for k = 0..N, as the broadcast to the neighbours.
void FormationController::publish_plan(time_us t,
                                       const std::array<Vec5, kDefaultHorizon + 1>& eta_plan,
                                       TrajectoryBroadcast* plan) const {
  plan->vehicle_index = config_.vehicle_index;
  plan->stamp = t;
  plan->period = config_.control_period;
  plan->length = static_cast<std::uint8_t>(kDefaultHorizon + 1);
  for (std::size_t k = 0; k <= kDefaultHorizon; ++k) plan->eta[k] = eta_plan[k];
}

// Predicted poses for the neighbours when no MPC plan exists: the kinematics (1) integrated
// with the current desired velocity held (explicit Euler at h, adequate for a formation hint).
void FormationController::rollout_kinematics(time_us t, const Vec5& nu_d,
                                             TrajectoryBroadcast* plan) const {
  const real_t h = seconds(config_.control_period);
  plan->vehicle_index = config_.vehicle_index;
  plan->stamp = t;
  plan->period = config_.control_period;
  plan->length = static_cast<std::uint8_t>(config_.horizon + 1);
  Vec5 eta = nav_.eta;
  for (std::uint8_t k = 0; k <= config_.horizon; ++k) {
    plan->eta[k] = eta;
    eta += h * (kinematics_J(eta) * nu_d);
  }
}

}  // namespace auv

namespace auv {

// Scheme (b): one OCP on the full dynamics; its plan's poses go to the neighbours. A numerical
// failure falls back to the bounded backstepping laws for this step, as in scheme (a).
Status FormationController::step_conventional_dlmpc(time_us t, ControlOutput* out) {
  const MpcInput in = mpc_input(t);
  ConvDlmpc::Output r;
  ConvDlmpc* conv = scheme_if<ConvDlmpc>();
  if (conv == nullptr) return Status::kNotReady;
  const Status s = conv->step(config_, model_, in, &r);
  if (s != Status::kOk) return mpc_fallback(t, SolverStats{}, r.stats, out);
  StepDiagnostics& d = out->diag;
  d.eta_error = r.eta_error;
  d.nu_desired = conv->solution().x[1].tail<5>();
  d.v_p = lyapunov_position(r.eta_error, config_.gains.lambda1);
  d.v_v = r.v_b;
  // Contraction constraint of [30]: only its tau-dependent parts (docs/baselines.md).
  d.v_v_rate_cmd = r.rate_cmd;
  d.v_v_rate_bound = r.rate_bound;
  d.tau_scale = r.comparison_clipped ? R(0) : R(1);
  d.iterations = r.stats.qp_iterations;
  d.solver_status = static_cast<std::uint8_t>(r.stats.status);
  d.mpc_velocity = r.stats;
  d.status = Status::kOk;

  out->command.stamp = t;
  out->command.tau = r.tau;
  publish_plan(t, r.eta_plan, &out->plan);
  return Status::kOk;
}

}  // namespace auv
