#include "firmware/app/vehicle_app.hpp"

#include <cmath>
#include <cstring>

#include "firmware/core/math.hpp"

namespace auv {
namespace {

// Degradation rank: entering a higher rank is immediate, leaving it needs recovery_hold.
int rank(VehicleMode m) {
  switch (m) {
    case VehicleMode::kRun:
      return 0;
    case VehicleMode::kFallback:
      return 1;
    case VehicleMode::kSafe:
      return 2;
    case VehicleMode::kIdle:
      return 3;
  }
  return 3;
}

constexpr time_us kMaxTimeout = 60000000;  // 60 s: parameter commands beyond are refused

}  // namespace

Status VehicleApp::init(const AppConfig& config) {
  // Everything is reset in place (no temporaries: the decoder alone is ~40 KB), and a failed
  // init leaves the app not ready rather than half-configured.
  ready_ = false;
  config_ = config;
  const Status s = primary_.configure(config.controller);
  if (s != Status::kOk) return s;
  encoder_.reset(config.frame_mode);
  decoder_.reset();
  decoder_.listen_none();
  const auto own = static_cast<std::uint16_t>(1u << config.controller.vehicle_index);
  decoder_.listen(can::MessageKind::kTimeSync, 1);
  decoder_.listen(can::MessageKind::kLeaderReference, 1);
  decoder_.listen(can::MessageKind::kMissionUpload, 1);
  decoder_.listen(can::MessageKind::kModeCommand, own);
  decoder_.listen(can::MessageKind::kParameterCommand, own);
  decoder_.listen(can::MessageKind::kNavPose, own);
  decoder_.listen(can::MessageKind::kNavVelocity, own);
  std::uint16_t neighbours = 0;
  const NeighbourSet& ns = config.controller.neighbours;
  for (std::uint8_t k = 0; k < ns.count; ++k) {
    neighbours = static_cast<std::uint16_t>(neighbours | (1u << ns.index[k]));
  }
  decoder_.listen(can::MessageKind::kTrajectory, neighbours);
  stamp_lead_ =
      config.max_stamp_lead > 0 ? config.max_stamp_lead : config.controller.control_period;
  decoder_.set_max_future(stamp_lead_);
  decoder_.set_time_source(config.time_master);
  commanded_ = config.autostart ? VehicleMode::kRun : VehicleMode::kIdle;
  mode_ = VehicleMode::kIdle;
  start_time_ = 0;
  started_ = false;
  have_nav_ = false;
  last_nav_ = 0;
  last_nav_rx_ = 0;
  last_nav_sample_ = NavSolution{};
  have_nav_sample_ = false;
  healthy_since_ = 0;
  nav_ok_since_ = 0;
  step_requested_ = false;
  step_time_ = 0;
  end_requested_ = false;
  sync_pending_ = false;
  sync_time_ = 0;
  step_begin_ = 0;
  for (NeighbourPlans& n : neighbours_) {
    n.have = {false, false};
    n.delivered_stamp = 0;
    n.delivered = false;
  }
  liveness_.reset(ns.count, config.controller.control_period + config.controller.control_period / 2,
                  config.neighbour_timeout);
  last_.command = ForceCommand{};
  last_.plan.length = 0;
  last_.diag = StepDiagnostics{};
  last_status_ = Status::kNotReady;
  counters_ = AppCounters{};
  decode_perf_ = control_perf_ = publish_perf_ = PerfCounter{};
  mission_rx_.reset();
  outbox_count_ = 0;
  held_frames_ = 0;
  ready_ = true;
  return Status::kOk;
}

void VehicleApp::on_frame(const can::CanFrame& f, time_us now) {
  if (!ready_) return;
  const std::uint64_t t0 = perf_now();
  if (decoder_.accept(f, now, &scratch_)) apply(scratch_, now);
  decode_perf_.add(perf_now() - t0);
}

bool VehicleApp::take_sync(time_us* t) {
  if (!sync_pending_) return false;
  sync_pending_ = false;
  *t = sync_time_;
  return true;
}

bool VehicleApp::take_step_request(time_us* t) {
  if (!step_requested_) return false;
  step_requested_ = false;
  *t = step_time_;
  return true;
}

void VehicleApp::apply(const can::Decoded& m, time_us now) {
  switch (m.type) {
    case can::DecodedType::kTimeSync:
      sync_pending_ = true;
      sync_time_ = m.sync.time;
      if ((m.sync.flags & kTimeSyncEnd) != 0) end_requested_ = true;
      if ((m.sync.flags & kTimeSyncStep) != 0) {
        step_requested_ = true;
        step_time_ = m.sync.time;
      }
      break;
    case can::DecodedType::kLeaderReference:
      ++counters_.commands_rx;
      apply_leader_reference(m.leader.helix);
      break;
    case can::DecodedType::kModeCommand: {
      ++counters_.commands_rx;
      if (m.mode.mode == VehicleMode::kFallback) break;  // automatic only
      if (m.mode.scheme != 255 && m.mode.scheme <= static_cast<std::uint8_t>(Scheme::kAstasmc) &&
          m.mode.scheme != static_cast<std::uint8_t>(config_.controller.scheme)) {
        ControllerConfig c = config_.controller;
        c.scheme = static_cast<Scheme>(m.mode.scheme);
        if (primary_.configure(c) == Status::kOk) {
          config_.controller = c;
        } else {
          (void)primary_.configure(config_.controller);  // (e.g. a scheme not in this build)
        }
        have_nav_ = false;  // configure() forgot the navigation sample
      }
      commanded_ = m.mode.mode;
      break;
    }
    case can::DecodedType::kParameterCommand: {
      ++counters_.commands_rx;
      const double v = m.param.value;
      if (!(v >= 0.0 && v <= static_cast<double>(kMaxTimeout) * 1e-6)) break;
      const auto us = static_cast<time_us>(v * 1e6 + 0.5);
      switch (m.param.id) {
        case ParameterId::kNavTimeout:
          config_.nav_timeout = us;
          break;
        case ParameterId::kNeighbourTimeout:
          config_.neighbour_timeout = us;
          liveness_.set_drop_after(us);
          break;
        case ParameterId::kRecoveryHold:
          config_.recovery_hold = us;
          break;
      }
      break;
    }
    case can::DecodedType::kNav:
      if (nav_frozen(m.nav)) {
        ++counters_.nav_frozen;  // refused: the navigation ages and times out to safe
      } else if (primary_.on_nav(m.nav) == Status::kOk) {
        have_nav_ = true;
        last_nav_ = m.nav.stamp;
        last_nav_rx_ = now;
        last_nav_sample_ = m.nav;
        have_nav_sample_ = true;
        ++counters_.nav_rx;
      } else {
        ++counters_.nav_rejected;
      }
      break;
    case can::DecodedType::kTrajectory: {
      const NeighbourSet& ns = config_.controller.neighbours;
      for (std::uint8_t k = 0; k < ns.count; ++k) {
        if (ns.index[k] != m.trajectory.vehicle_index) continue;
        NeighbourPlans& n = neighbours_[k];
        // Replace the older (or an empty) slot.
        std::size_t slot = 0;
        if (n.have[0] && (!n.have[1] || n.plan[1].stamp < n.plan[0].stamp)) slot = 1;
        n.plan[slot] = m.trajectory;
        n.have[slot] = true;
        liveness_.heard(k, now);  // by receive time: the sender's stamp is not a clock of ours
        break;
      }
      break;
    }
    case can::DecodedType::kForce:
    case can::DecodedType::kStatus:
    case can::DecodedType::kMissionUpload:
      apply_mission_part(m.upload);
      break;
    case can::DecodedType::kMissionAck:
      break;
  }
}

// A new virtual-leader helix: validated before use; a refused one is counted and the last good
// reference stays in force (the controller is not touched).
void VehicleApp::apply_leader_reference(const HelixParams& helix) {
  const ReferencePath& now = config_.controller.reference;
  if (now.kind == PathKind::kHelix && std::memcmp(&helix, &now.helix, sizeof(HelixParams)) == 0) {
    return;  // unchanged (it is repeated periodically): do not reset the controller
  }
  if (validate(helix) != Status::kOk) {
    ++counters_.references_rejected;
    return;
  }
  // Swapped in place rather than on a copy of the configuration (which would put a whole
  // ControllerConfig, route segments and all, on the MCU's stack): a helix only touches the
  // path's kind and helix, so those two are what a refusal restores.
  ReferencePath& ref = config_.controller.reference;
  const PathKind old_kind = ref.kind;
  const HelixParams old_helix = ref.helix;
  ref.kind = PathKind::kHelix;
  ref.helix = helix;
  if (primary_.configure(config_.controller) != Status::kOk) {
    ++counters_.references_rejected;
    ref.kind = old_kind;
    ref.helix = old_helix;
    (void)primary_.configure(config_.controller);  // keep the old reference
  }
  have_nav_ = false;  // configure() forgot the navigation sample
}

void VehicleApp::apply_mission_part(const MissionUploadPart& p) {
  MissionAck acks[2];
  const std::size_t n =
      mission_rx_.on_part(p, config_.controller.vehicle_index, config_.controller, acks);
  for (std::size_t k = 0; k < n; ++k) send_ack(acks[k]);
  counters_.mission = mission_rx_.counters();
}

// Queued at once (outside a step): the driver sends it after this frame, or with the next step.
void VehicleApp::send_ack(const MissionAck& a) {
  held_frames_ = outbox_count_;  // (anything still unsent stays in front of it)
  const std::size_t n =
      encoder_.encode(config_.controller.vehicle_index, a, outbox_.data() + outbox_count_,
                      kOutboxFrames - outbox_count_);
  push_frames(n);
  held_frames_ = outbox_count_;
}

// An accepted mission whose time has come replaces the path and formation changes at this step
// boundary (before the step samples the reference); the configuration follows, so a later
// reconfiguration (a scheme or leader-reference command) keeps it.
void VehicleApp::swap_in_due_mission(time_us t) {
  if (!mission_rx_.take_due(t)) return;
  if (primary_.replace_mission(mission_rx_.pending_path(), mission_rx_.pending_schedule()) !=
      Status::kOk) {
    return;  // (check_mission validated both against this configuration: cannot happen)
  }
  config_.controller.reference = mission_rx_.pending_path();
  config_.controller.offset_changes = mission_rx_.pending_schedule();
  push_frames(encoder_.encode(config_.controller.vehicle_index, mission_rx_.active_ack(),
                              outbox_.data() + outbox_count_, kOutboxFrames - outbox_count_));
  counters_.mission = mission_rx_.counters();
}

void VehicleApp::apply_neighbour_plans(time_us t) {
  const NeighbourSet& ns = config_.controller.neighbours;
  for (std::uint8_t k = 0; k < ns.count; ++k) {
    NeighbourPlans& n = neighbours_[k];
    int best = -1;
    for (int s = 0; s < 2; ++s) {
      if (!n.have[s] || n.plan[s].stamp >= t) continue;
      if (best < 0 || n.plan[s].stamp > n.plan[best].stamp) best = s;
    }
    if (best < 0) continue;
    const TrajectoryBroadcast& p = n.plan[best];
    if (n.delivered && p.stamp <= n.delivered_stamp) continue;
    if (primary_.on_trajectory(p) == Status::kOk) {
      ++counters_.traj_rx;
    } else {
      ++counters_.traj_rejected;
    }
    n.delivered = true;
    n.delivered_stamp = p.stamp;
  }
}

// A neighbour silent for neighbour_timeout leaves the cost; one heard again is back in it (its
// plan was delivered by apply_neighbour_plans just before).
void VehicleApp::update_neighbour_links(time_us t) {
  const NeighbourLiveness::Changes c = liveness_.update(t);
  for (std::uint8_t k = 0; k < liveness_.count(); ++k) {
    if ((c.dropped >> k) & 1u) {
      primary_.drop_neighbour(k);
      ++counters_.neighbour_drops;
    }
    if ((c.rejoined >> k) & 1u) ++counters_.neighbour_rejoins;
  }
  if (liveness_.leader_only()) ++counters_.leader_only_steps;
}

std::uint8_t VehicleApp::neighbours_lost() const {
  static_assert(kMaxNeighbours <= 8, "the status field neighbours_lost has 8 bits");
  return static_cast<std::uint8_t>(liveness_.mask(NeighbourLink::kDropped));
}

// A later sample whose pose is bit for bit the last accepted one while that one said the
// vehicle moves (by more than 1 mm or 0.1 mrad over the interval) is a frozen sensor, not a
// vehicle at rest: the pose cannot stand still at a non-zero velocity.
bool VehicleApp::nav_frozen(const NavSolution& n) const {
  // (Not have_nav_: entering safe forgets the navigation, not what the sensor last said.)
  if (!have_nav_sample_ || n.stamp <= last_nav_sample_.stamp) return false;
  const NavSolution& p = last_nav_sample_;
  for (int k = 0; k < 5; ++k) {
    if (n.eta[k] != p.eta[k]) return false;
  }
  const real_t dt = seconds(n.stamp - p.stamp);
  const real_t lin = p.nu.head<3>().cwiseAbs().maxCoeff() * dt;
  const real_t ang = p.nu.tail<2>().cwiseAbs().maxCoeff() * dt;
  return lin > R(1e-3) || ang > R(1e-4);
}

// Navigation age by receive time: a stamp cannot make a sample look younger than its receive
// time (plus the allowed lead) says it is.
bool VehicleApp::nav_fresh(time_us t) const {
  if (!have_nav_) return false;
  const time_us latest = last_nav_rx_ + stamp_lead_;
  const time_us age_from = last_nav_ < latest ? last_nav_ : latest;
  return t <= age_from + config_.nav_timeout;
}

// What may be sent to the thrusters: finite and inside the force box.
bool VehicleApp::command_ok(const Vec5& tau) const {
  if (!all_finite(tau)) return false;
  const Vec5& box = config_.controller.limits.tau_max;
  for (int k = 0; k < 5; ++k) {
    if (!(std::fabs(tau[k]) <= box[k])) return false;
  }
  return true;
}

void VehicleApp::push_frames(std::size_t n) {
  if (n == 0) {
    ++counters_.encode_failures;
    return;
  }
  outbox_count_ += n;
}

void VehicleApp::prepare_step(time_us t) {
  if (!ready_) return;
  outbox_count_ = held_frames_;  // mission answers not yet sent go out with this step
  held_frames_ = 0;
  step_begin_ = perf_now();
  if (!started_) {
    started_ = true;
    start_time_ = t;
  }
  swap_in_due_mission(t);
  apply_neighbour_plans(t);
  update_neighbour_links(t);
}

void VehicleApp::finish_step(time_us t) {
  if (!ready_) return;
  const std::uint64_t t0 = step_begin_;
  const bool nav_ok = nav_fresh(t);
  if (!nav_ok)
    nav_ok_since_ = t + 1;  // "not yet": the earliest recovery is from later on
  else if (nav_ok_since_ > t)
    nav_ok_since_ = t;

  ControlOutput primary_out;
  bool primary_ok = false;
  if (commanded_ == VehicleMode::kRun && nav_ok) {
    last_status_ = primary_.step(t, &primary_out);
    primary_ok = last_status_ == Status::kOk;
  }
  const bool healthy = primary_ok;
  if (!healthy)
    healthy_since_ = t + 1;
  else if (healthy_since_ > t)
    healthy_since_ = t;

  // The mode the conditions ask for, then the hysteresis when it is less degraded.
  VehicleMode target = VehicleMode::kRun;
  if (commanded_ == VehicleMode::kIdle) {
    target = VehicleMode::kIdle;
  } else if (commanded_ == VehicleMode::kSafe || !nav_ok) {
    target = VehicleMode::kSafe;
  } else if (!healthy) {
    target = VehicleMode::kFallback;
  }
  if (target != VehicleMode::kIdle && mode_ != VehicleMode::kIdle && rank(target) < rank(mode_)) {
    if (mode_ == VehicleMode::kSafe && t < nav_ok_since_ + config_.recovery_hold) {
      target = VehicleMode::kSafe;
    } else if (target == VehicleMode::kRun && t < healthy_since_ + config_.recovery_hold) {
      target = VehicleMode::kFallback;
    }
  }

  ControlOutput out;
  bool with_plan = false;
  if (target == VehicleMode::kRun) {
    out = primary_out;
    with_plan = true;
    if (out.diag.mpc_fallback) {
      // The controller applied its fallback laws for this step (an MPC layer failed).
      target = VehicleMode::kFallback;
      ++counters_.fallback_steps;
      ++counters_.solver_fallbacks;
    }
  } else if (target == VehicleMode::kFallback) {
    last_status_ = primary_.step_fallback(t, &out);
    if (last_status_ == Status::kOk) {
      with_plan = true;
      ++counters_.fallback_steps;
    } else {
      target = VehicleMode::kSafe;
    }
  }
  // Every command is checked before it is sent: what the thrusters will deliver is the command
  // inside the force box, and a non-finite one is replaced by zero force (safe mode).
  if (with_plan) {
    out.command.tau = clip(out.command.tau, config_.controller.limits.tau_max);
    if (!command_ok(out.command.tau)) {
      ++counters_.nonfinite_commands;
      with_plan = false;
      target = VehicleMode::kSafe;
      last_status_ = Status::kNonFinite;
      nav_ok_since_ = t + 1;  // leaving safe needs recovery_hold of good steps
      healthy_since_ = t + 1;
    }
  }
  if (!with_plan) {
    out.diag = StepDiagnostics{};  // (the plan is not published)
    out.diag.status = last_status_;
    out.command.stamp = t;
    out.command.tau = Vec5::Zero();
    if (target == VehicleMode::kSafe) ++counters_.safe_steps;
  }
  if (target == VehicleMode::kSafe && mode_ != VehicleMode::kSafe) {
    // Entering safe: forget estimates and plans, they are no longer about the present.
    primary_.reset();
    have_nav_ = false;
  }
  primary_.on_applied_force(out.command.tau);
  mode_ = target;
  last_ = out;
  ++counters_.steps;
  const std::uint64_t t1 = perf_now();
  control_perf_.add(t1 - t0);

  publish(t, with_plan);
  const std::uint64_t t2 = perf_now();
  publish_perf_.add(t2 - t1);
  if (config_.perf_clock != nullptr && t2 - t0 > config_.controller.control_period) {
    ++counters_.deadline_misses;
  }
}

void VehicleApp::publish(time_us t, bool with_plan) {
  const std::uint8_t v = config_.controller.vehicle_index;
  // Order matters for lockstep: the plan goes out before the force command, so every
  // neighbour has it before the simulator (which waits for all force commands) moves on.
  if (with_plan) {
    push_frames(
        encoder_.encode(last_.plan, outbox_.data() + outbox_count_, kOutboxFrames - outbox_count_));
  }
  push_frames(encoder_.encode(v, last_.command, outbox_.data() + outbox_count_,
                              kOutboxFrames - outbox_count_));
  ControllerStatusMsg st;
  st.stamp = t;
  st.mode = mode_;
  st.scheme = static_cast<std::uint8_t>(config_.controller.scheme);
  st.ctrl_status = static_cast<std::uint8_t>(last_.diag.status);
  st.solver_status = last_.diag.solver_status;
  st.iterations = last_.diag.iterations;
  st.deadline_misses = static_cast<std::uint16_t>(
      counters_.deadline_misses > 0xFFFF ? 0xFFFF : counters_.deadline_misses);
  st.frames_dropped = decoder_.drops().total();
  st.nav_rx = counters_.nav_rx;
  st.traj_rx = counters_.traj_rx;
  st.neighbours_lost = neighbours_lost();
  st.decode = decode_perf_.timing();
  st.control = control_perf_.timing();
  st.publish = publish_perf_.timing();
  push_frames(
      encoder_.encode(v, st, outbox_.data() + outbox_count_, kOutboxFrames - outbox_count_));
}

}  // namespace auv
