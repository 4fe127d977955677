#include "sim_host/runner/sil_runner.hpp"

#include <memory>
#include <stdexcept>
#include <string>

#include "firmware/formation/neighbour_liveness.hpp"
#include "firmware/mission/mission_receiver.hpp"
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

namespace {

// The controllers in this process: navigation and the neighbours' plans are handed over as
// the values a CAN frame would carry, the scenario's mission as the MissionUpload parts a
// vehicle receives (assembled and checked by the firmware's MissionReceiver, swapped in at the
// first step); the applied force is fed back directly.
class InProcessTransport final : public Transport {
 public:
  InProcessTransport(const Scenario& s, const RunOptions& options)
      : s_(s), options_(options), controllers_(s.vehicles.size()), upload_(scenario_upload(s)) {
    for (std::size_t i = 0; i < controllers_.size(); ++i) {
      const ControllerConfig cfg = boot_config(s, controller_config(s, i));
      const Status st = controllers_[i].configure(cfg);
      links_[i].reset(cfg.neighbours.count, cfg.control_period + cfg.control_period / 2,
                      5 * cfg.control_period);  // the CAN SIL's vehicles' neighbour_timeout
      in_fleet_[i] = in_fleet(s.fleet_events, i, 0.0);
      if (st != Status::kOk) {
        const ObserverCheck oc = check(observer_settings(cfg));
        throw std::runtime_error(
            "vehicle " + std::to_string(i + 1) + ": controller rejected its configuration: " +
            to_string(st) + (oc != ObserverCheck::kOk ? std::string(": ") + to_string(oc) : ""));
      }
    }
  }

  // A helix is part of the configuration; a scenario's mission is uploaded to every vehicle,
  // and every vehicle must accept it.
  void start(const ReferencePath&) override {
    for (std::size_t i = 0; i < controllers_.size(); ++i) {
      rx_[i].reset();
      MissionAck last;
      bool answered = false;
      for (const MissionUploadPart& p : upload_) {
        MissionAck acks[2];
        const std::size_t n =
            rx_[i].on_part(p, static_cast<std::uint8_t>(i), controllers_[i].config(), acks);
        if (n > 0) {
          last = acks[n - 1];
          answered = true;
        }
      }
      if (upload_.empty()) continue;
      if (!answered) {
        throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                                 " did not answer the scenario's mission upload");
      }
      if (last.state == MissionState::kRefused) throw std::runtime_error(refusal_text(i, last));
    }
  }
  void deliver_nav(std::size_t i, const NavSolution& nav) override {
    // A vehicle (re)joining the fleet starts afresh, as a vehicle's safe mode forgets its
    // estimates and plans while its navigation is missing (firmware/app/vehicle_app.hpp); the
    // mission it flies stays (the app keeps it in its configuration).
    if (!in_fleet_[i]) {
      (void)controllers_[i].configure(boot_config(s_, controller_config(s_, i)));
      if (mission_active_[i]) swap_in(i);
      in_fleet_[i] = true;
    }
    controllers_[i].on_nav(nav);
  }

  void control_step(time_us t, std::vector<StepOutcome>* out) override {
    const std::size_t n = controllers_.size();
    // The broadcasts due now first (normally last step's; each delivered once, received at
    // the previous control instant, as the lockstep CAN drivers receive it), then the
    // neighbour links judged by receive time, then every vehicle computes on the same
    // information.
    const double t_s = static_cast<double>(t) * 1e-6;
    std::size_t kept = 0;
    for (std::size_t p = 0; p < pending_.size(); ++p) {
      const Pending& b = pending_[p];
      if (b.due > step_) {
        pending_[kept++] = b;
        continue;
      }
      for (std::size_t j = 0; j < n; ++j) {
        if (!(s_.adjacency[j][b.sender] > 0) || faults_->bus_off(j, t_s)) continue;
        // What a vehicle's decoder lets through: a plan not newer than the last one received
        // from that sender (a repeat, or one overtaken by its successor) is dropped as stale.
        if (heard_stamp_[j][b.sender].first && b.plan.stamp <= heard_stamp_[j][b.sender].second)
          continue;
        heard_stamp_[j][b.sender] = {true, b.plan.stamp};
        controllers_[j].on_trajectory(b.plan);
        const NeighbourSet& ns = controllers_[j].config().neighbours;
        for (std::uint8_t k = 0; k < ns.count; ++k) {
          if (ns.index[k] == b.sender) links_[j].heard(k, prev_t_);
        }
      }
    }
    pending_.resize(kept);
    for (std::size_t j = 0; j < n; ++j) {
      if (!in_fleet(s_.fleet_events, j, t_s)) in_fleet_[j] = false;
      const NeighbourLiveness::Changes c = links_[j].update(t);
      for (std::uint8_t k = 0; k < links_[j].count(); ++k) {
        if ((c.dropped >> k) & 1u) controllers_[j].drop_neighbour(k);
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (rx_[i].take_due(t)) {  // an accepted mission at its effective time
        swap_in(i);
        mission_active_[i] = true;
      }
      ControlOutput c;
      if (options_.on_controller_step_begin)
        options_.on_controller_step_begin(i, controllers_[i], t);
      const Status st = controllers_[i].step(t, &c);
      if (options_.on_controller_step) options_.on_controller_step(i, controllers_[i]);
      if (st != Status::kOk) {
        c.command.tau = Vec5::Zero();  // no command: thrusters idle
        c.diag.status = st;
      } else {
        const FaultPlan::BroadcastFate fate = faults_->broadcast(i, t_s);
        for (int copy = 0; copy < fate.copies; ++copy) {
          const Pending p{step_ + 1 + fate.delay, i, c.plan};
          if (fate.after_next) {
            reordered_[i].push_back(p);
          } else {
            pending_.push_back(p);
          }
        }
        if (!fate.after_next) {  // the ones held back go right after this one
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

  void applied(std::size_t i, const Vec5d& tau_applied) override {
    controllers_[i].on_applied_force(tau_applied.cast<real_t>());
  }
  void solver_caps(std::size_t i, std::uint16_t caps) override {
    controllers_[i].set_solver_caps(caps);
  }

 private:
  void swap_in(std::size_t i) {
    if (controllers_[i].replace_mission(rx_[i].pending_path(), rx_[i].pending_schedule()) !=
        Status::kOk) {
      throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                               ": the controller refused the accepted mission");
    }
  }

  const Scenario& s_;
  const RunOptions& options_;
  std::vector<FormationController> controllers_;
  std::vector<MissionUploadPart> upload_;
  std::vector<MissionReceiver> rx_ = std::vector<MissionReceiver>(controllers_.size());
  std::vector<bool> mission_active_ = std::vector<bool>(controllers_.size(), false);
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
  std::vector<NeighbourLiveness> links_ = std::vector<NeighbourLiveness>(controllers_.size());
  std::vector<bool> in_fleet_ = std::vector<bool>(controllers_.size(), true);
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
