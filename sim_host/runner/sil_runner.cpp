#include "sim_host/runner/sil_runner.hpp"

#include <memory>
#include <stdexcept>
#include <string>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/core/math.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/runner/fleet_loop.hpp"
#include "sim_host/runner/mission_upload.hpp"

namespace auv::sim {
namespace {

Vec5 to_real(const Vec5d& v) {
  return v.cast<real_t>();
}
}  // namespace

ControllerConfig controller_config(const Scenario& s, std::size_t i) {
  // The controller's own settings come from the scenario as loaded; what follows is per vehicle
  // or what the simulator shares with the controller (kept in double on the simulator side).
  ControllerConfig c = s.controller;
  c.vehicle_index = static_cast<std::uint8_t>(i);
  if (!parse_scheme(s.scheme.c_str(), &c.scheme)) {
    throw std::runtime_error("unknown scheme " + s.scheme);
  }
  // Scheme (a) may carry its own weights ([hierarchical_dlmpc]); every other scheme uses [gains].
  if (c.scheme == Scheme::kHierarchicalDlmpc) c.weights = s.hierarchical_weights;
  c.nominal.mass = to_real(s.mass);
  c.nominal.linear_damping = to_real(s.linear_damping);
  c.nominal.quadratic_damping = to_real(s.quadratic_damping);
  c.nominal.rigid_mass = static_cast<real_t>(s.rigid_mass);
  c.nominal.z_g = static_cast<real_t>(s.z_g);
  c.nominal.z_b = static_cast<real_t>(s.z_b);
  c.reference = reference_path(s);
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
  // Formation changes: this vehicle's new offset and its neighbour slots' relative offsets.
  const std::vector<FormationChangeSpec>& changes = s.mission.changes;
  c.offset_changes.count = static_cast<std::uint8_t>(changes.size());
  for (std::size_t k = 0; k < changes.size() && k < kMaxFormationChanges; ++k) {
    OffsetChange& oc = c.offset_changes.change[k];
    oc.start = static_cast<real_t>(changes[k].time);
    oc.duration = static_cast<real_t>(changes[k].duration);
    oc.offset = to_real(changes[k].offsets[i]);
    for (std::uint8_t n = 0; n < c.neighbours.count; ++n) {
      oc.relative[n] = to_real(changes[k].offsets[i] - changes[k].offsets[c.neighbours.index[n]]);
    }
  }
  c.limits.nu_max = to_real(s.nu_max);
  c.limits.tau_max = to_real(s.tau_max);
  c.limits.z_min = static_cast<real_t>(s.z_min);
  c.limits.z_max = static_cast<real_t>(s.z_max);
  c.limits.theta_max = static_cast<real_t>(s.theta_max);
  c.control_period = micros(s.control_period);
  c.nav_period = micros(s.nav_period);
  return c;
}

AppConfig vehicle_app_config(const Scenario& s, std::size_t i) {
  AppConfig a;
  a.controller = controller_config(s, i);
  a.nav_timeout = 5 * a.controller.nav_period;
  a.neighbour_timeout = 5 * a.controller.control_period;
  a.recovery_hold = 5 * a.controller.control_period;
  a.autostart = true;
  return a;
}

namespace {

// Every vehicle's program in this process: the firmware's VehicleApp (its modes, navigation
// freshness, neighbour links and mission handling: what a real vehicle runs), handed each
// message as its decoder would deliver it — with the receive time of the lockstep CAN driver
// (its clock: the vehicle's last step time) and the decoder's acceptance rules (a navigation
// sample that cannot be encoded is not sent, a plan not newer than the last one from its sender
// is stale) — and stepped at every control instant; neighbours' plans are exchanged directly.
// Nothing of the vehicle's behaviour is modelled here, so a run equals the CAN SIL's.
class InProcessTransport final : public Transport {
 public:
  InProcessTransport(const Scenario& s, const RunOptions& options)
      : s_(s), options_(options), apps_(s.vehicles.size()), upload_(scenario_upload(s)) {
    for (std::size_t i = 0; i < apps_.size(); ++i) {
      AppConfig cfg = vehicle_app_config(s, i);
      cfg.controller = boot_config(s, cfg.controller);
      const Status st = apps_[i].init(cfg);
      if (st != Status::kOk) {
        const ObserverCheck oc = check(observer_settings(cfg.controller));
        throw std::runtime_error(
            "vehicle " + std::to_string(i + 1) + ": controller rejected its configuration: " +
            to_string(st) + (oc != ObserverCheck::kOk ? std::string(": ") + to_string(oc) : ""));
      }
    }
    acks_.listen_none();
    acks_.listen(can::MessageKind::kMissionAck, 0xFFFF);
  }

  // A helix is sent as the leader reference; a scenario's mission is uploaded to every vehicle,
  // and every vehicle must accept it (its first answer counts, as over CAN).
  void start(const ReferencePath& reference) override {
    if (reference.kind == PathKind::kHelix) {
      msg_.type = can::DecodedType::kLeaderReference;
      msg_.leader.helix = reference.helix;
      for (std::size_t i = 0; i < apps_.size(); ++i) hand(i, msg_);
    }
    if (upload_.empty()) return;
    std::vector<bool> answered(apps_.size(), false);
    for (const MissionUploadPart& p : upload_) {
      msg_.type = can::DecodedType::kMissionUpload;
      msg_.upload = p;
      for (std::size_t i = 0; i < apps_.size(); ++i) {
        hand(i, msg_);
        read_acks(i, &answered);
      }
    }
    for (std::size_t i = 0; i < apps_.size(); ++i) {
      if (!answered[i]) {
        throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                                 " did not answer the scenario's mission upload");
      }
    }
  }

  void deliver_nav(std::size_t i, const NavSolution& nav) override {
    // A non-finite sample (an injected fault) cannot be encoded: the vehicle sees a dropout.
    if (!all_finite(nav.eta) || !all_finite(nav.nu)) return;
    msg_.type = can::DecodedType::kNav;
    msg_.vehicle = static_cast<std::uint8_t>(i);
    msg_.nav = nav;
    hand(i, msg_);
  }

  void control_step(time_us t, std::vector<StepOutcome>* out) override {
    const std::size_t n = apps_.size();
    // The broadcasts due now first (normally last step's; each delivered once, received at
    // the previous control instant, when it was on the bus, as the lockstep CAN drivers receive
    // it), then every vehicle steps on the same information.
    const double t_s = static_cast<double>(t) * 1e-6;
    const double on_bus = static_cast<double>(prev_t_) * 1e-6;
    std::size_t kept = 0;
    for (std::size_t p = 0; p < pending_.size(); ++p) {
      const Pending& b = pending_[p];
      if (b.due > step_) {
        pending_[kept++] = b;
        continue;
      }
      msg_.type = can::DecodedType::kTrajectory;
      msg_.vehicle = static_cast<std::uint8_t>(b.sender);
      msg_.trajectory = b.plan;
      for (std::size_t j = 0; j < n; ++j) {
        if (!(s_.adjacency[j][b.sender] > 0) || faults_->bus_off(j, on_bus)) continue;
        // What a vehicle's decoder lets through: a plan not newer than the last one received
        // from that sender (a repeat, or one overtaken by its successor) is dropped as stale.
        if (heard_stamp_[j][b.sender].first && b.plan.stamp <= heard_stamp_[j][b.sender].second)
          continue;
        heard_stamp_[j][b.sender] = {true, b.plan.stamp};
        hand(j, msg_);
      }
    }
    pending_.resize(kept);
    for (std::size_t i = 0; i < n; ++i) {
      VehicleApp& app = apps_[i];
      app.prepare_step(t);
      if (options_.on_controller_step_begin)
        options_.on_controller_step_begin(i, app.controller(), t);
      app.finish_step(t);
      if (options_.on_controller_step) options_.on_controller_step(i, app.controller());
      app.clear_outbox();  // (nobody listens to the frames; the values are taken below)
      clock_[i] = t;
      const ControlOutput& c = app.last_output();
      // Counted once per vehicle and step, as the CAN transport does.
      const FaultPlan::BroadcastFate fate = faults_->broadcast(i, t_s);
      // A vehicle publishes its plan in run and fallback (VehicleApp::publish).
      if (app.mode() == VehicleMode::kRun || app.mode() == VehicleMode::kFallback) {
        for (int copy = 0; copy < fate.copies; ++copy) {
          const Pending p{step_ + 1 + fate.delay, i, c.plan};
          if (fate.after_next) {
            reordered_[i].push_back(p);
          } else {
            pending_.push_back(p);
          }
        }
        if (!fate.after_next && fate.copies > 0) {  // the ones held back go right after it
          for (Pending p : reordered_[i]) {
            p.due = step_ + 1 + fate.delay;
            pending_.push_back(p);
          }
          reordered_[i].clear();
        }
      }
      (*out)[i].tau_cmd = c.command.tau.cast<double>();
      (*out)[i].diag = c.diag;
    }
    prev_t_ = t;
    ++step_;
  }

  // (The app takes its own command inside the box as applied when it steps.)
  void solver_caps(std::size_t i, std::uint16_t caps) override { apps_[i].set_solver_caps(caps); }
  void overrun(std::size_t i, time_us) override { apps_[i].note_deadline_miss(); }

 private:
  // Vehicle i receives m at its lockstep clock.
  void hand(std::size_t i, const can::Decoded& m) { apps_[i].on_message(m, clock_[i]); }

  // Vehicle i's answers to a mission part (in its outbox), read as the simulator's decoder
  // reads them over CAN; a refusal ends the run naming the vehicle and the reason.
  void read_acks(std::size_t i, std::vector<bool>* answered) {
    const VehicleApp& app = apps_[i];
    for (std::size_t k = 0; k < app.outbox_size(); ++k) {
      if (!acks_.accept(app.outbox()[k], 0, &ack_) || ack_.type != can::DecodedType::kMissionAck)
        continue;
      const std::size_t v = ack_.vehicle;
      if (v >= apps_.size() || ack_.ack.mission_id != kScenarioMissionId || (*answered)[v])
        continue;
      if (ack_.ack.state == MissionState::kRefused)
        throw std::runtime_error(refusal_text(v, ack_.ack));
      (*answered)[v] = true;
    }
    apps_[i].clear_outbox();
  }

  const Scenario& s_;
  const RunOptions& options_;
  std::vector<VehicleApp> apps_;
  std::vector<MissionUploadPart> upload_;
  std::vector<time_us> clock_ = std::vector<time_us>(apps_.size(), 0);  // each lockstep clock
  can::Decoded msg_;  // (large: kept here, not on the stack)
  can::Decoder acks_;
  can::Decoded ack_;
  // Broadcasts on their way: delivered at control step `due` (normally the next one).
  struct Pending {
    std::uint64_t due;
    std::size_t sender;
    TrajectoryBroadcast plan;
  };
  std::vector<Pending> pending_;
  // Per sender: broadcasts held back by a broadcast_reorder fault until its next broadcast.
  std::vector<std::vector<Pending>> reordered_ =
      std::vector<std::vector<Pending>>(s_.vehicles.size());
  // Per receiver and sender: the stamp of the last plan delivered.
  std::vector<std::vector<std::pair<bool, time_us>>> heard_stamp_ =
      std::vector<std::vector<std::pair<bool, time_us>>>(
          s_.vehicles.size(), std::vector<std::pair<bool, time_us>>(s_.vehicles.size()));
  std::uint64_t step_ = 0;
  time_us prev_t_ = 0;  // the previous control instant (the receive clock of its broadcasts)
};

}  // namespace

std::string in_process_refusal(const Scenario& s) {
  for (std::size_t n = 0; n < s.faults.size(); ++n) {
    const FaultKind k = s.faults[n].kind;
    if (k == FaultKind::kNodeKill || k == FaultKind::kNodeStop) {
      return "field 'faults[" + std::to_string(n) + "].kind': \"" + fault_kind_name(k) +
             "\" stops the vehicle firmware, which the in-process SIL does not run; run it "
             "over CAN (auv_can_sil, in process or with --spawn-firmware)";
    }
  }
  return "";
}

RunLog run_sil(const Scenario& s, const RunOptions& options) {
  const std::string refused = in_process_refusal(s);
  if (!refused.empty()) throw ScenarioError(refused);
  auto transport = std::make_unique<InProcessTransport>(s, options);
  LoopOptions loop;
  loop.progress = options.progress;
  loop.label = "simulating";
  loop.on_step = options.on_step;
  return run_fleet(s, *transport, loop);
}

}  // namespace auv::sim
