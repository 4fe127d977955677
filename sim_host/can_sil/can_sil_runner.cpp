#include "sim_host/can_sil/can_sil_runner.hpp"

#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "firmware/app/lockstep_driver.hpp"
#include "firmware/core/math.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "hal/bus_contract.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/mem/mem_bus.hpp"
#include "sim_host/can_sil/firmware_processes.hpp"
#include "sim_host/can_sil/vehicle_file.hpp"
#include "sim_host/runner/fleet_loop.hpp"
#include "sim_host/runner/mission_upload.hpp"

namespace auv::sim {
namespace {

std::uint64_t mono_us() {
  return hal::MonotonicClock{}.now_us();
}

bool is_kind(const can::CanFrame& f, can::MessageKind want) {
  can::MessageKind k{};
  std::uint8_t v = 0;
  return can::classify_id(f.id, &k, &v) && k == want;
}

// Firmware that runs elsewhere (other processes, another computer): nothing to run here; the
// simulator waits for its frames on the wall clock. If the simulator owns the processes it can
// stop, continue, kill and restart them (node faults) and see one that ended.
struct ExternalFirmware {
  static constexpr bool kInProcess = false;
  FirmwareProcesses* processes = nullptr;
  double signal_timeout_s = 2.0;
  void set_faults(const FaultPlan*) {}  // (between processes the bus is not ours to filter)
  // (nor the vehicles' programs ours to reach: their own loops see their own overruns)
  void solver_caps(std::size_t, std::uint16_t) {}
  void overrun(std::size_t) {}
  void set_time(time_us) {}
  void run(time_us) {}
  // (what a firmware elsewhere computed stays there: only ControllerStatus reports it)
  void diagnostics(std::size_t, StepDiagnostics*) const {}
  bool can_control() const { return processes != nullptr; }
  bool stop(std::size_t i) { return processes->stop(i, signal_timeout_s); }
  void resume(std::size_t i) { processes->resume(i); }
  void kill(std::size_t i) {
    if (processes != nullptr) processes->kill(i);
  }
  bool restart(std::size_t i, std::string* error) { return processes->start(i, error); }
  bool exited(std::size_t i) { return processes != nullptr && !processes->running(i); }
  std::string how_ended(std::size_t i) const {
    return processes != nullptr ? processes->how_ended(i) : "";
  }
};

// Every vehicle's firmware in this process, one port each on an in-memory bus, each under the
// lockstep driver. run() lets every vehicle handle what the bus holds for it.
class InProcessFirmware {
 public:
  using Bus = hal::MemBus<kMaxVehicles + 1, 4096>;
  static constexpr bool kInProcess = true;

  InProcessFirmware(const Scenario& s, can::FrameMode mode, const InProcessHooks& hooks)
      : bus_(std::make_unique<Bus>()),
        apps_(std::make_unique<std::vector<VehicleApp>>(s.vehicles.size())) {
    const std::size_t n = s.vehicles.size();
    ports_.reserve(n);
    drivers_.reserve(n);
    state_.assign(n, NodeState::kRunning);
    for (std::size_t i = 0; i < n; ++i) {
      configs_.push_back(app_config(s, i, mode));
      // At start a vehicle holds its configuration without the scenario's mission, which the
      // simulator uploads (a restarted one starts from its whole vehicle file, mission included).
      AppConfig boot = configs_[i];
      boot.controller = boot_config(s, boot.controller);
      const Status st = (*apps_)[i].init(boot);
      if (st != Status::kOk) {
        throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                                 ": firmware rejected its configuration: " + to_string(st));
      }
      ports_.push_back(VehiclePort{&bus_->port(i), &hooks, i, &now_, &faults_, &held_,
                                   micros(s.control_period)});
      drivers_.push_back(std::make_unique<LockstepDriver<VehiclePort>>((*apps_)[i], ports_.back()));
    }
  }

  Bus::Port& simulator_port() { return bus_->port(ports_.size()); }
  void set_faults(const FaultPlan* f) { faults_ = f; }
  void set_time(time_us t) { bus_->set_time(t); }
  void run(time_us t) {
    bus_->set_time(t);
    now_ = t;
    // Delayed broadcasts whose time has come go on the bus first, in the order they were sent.
    std::size_t kept = 0;
    for (std::size_t k = 0; k < held_.size(); ++k) {
      if (held_[k].due <= t) {
        (void)bus_->port(held_[k].vehicle).send(held_[k].frame, 0);
      } else {
        held_[kept++] = held_[k];
      }
    }
    held_.resize(kept);
    // Until every queue is empty: what a vehicle sends now (its trajectory after its step) is
    // received now by every listener, lower ids included, as on a real bus, so a receiver's
    // silent interface (bus_off) is judged when the frame is on the bus. Vehicles send only when
    // they step or answer a mission part, so the second pass finds only trajectories.
    for (int pass = 0; pass < 3; ++pass) {
      bool any = false;
      for (std::size_t i = 0; i < ports_.size(); ++i) any = serve(i) || any;
      if (!any) break;
    }
  }
  const std::vector<VehicleApp>& apps() const { return *apps_; }
  // What vehicle i's last step reported (read from the app in this process, as a debugger
  // would: the record equals the in-process SIL's; over the bus only ControllerStatus goes).
  void diagnostics(std::size_t i, StepDiagnostics* d) const { *d = (*apps_)[i].last_output().diag; }
  void solver_caps(std::size_t i, std::uint16_t caps) { (*apps_)[i].set_solver_caps(caps); }
  // The vehicle's step overran its period: what its driver's clock would report.
  void overrun(std::size_t i) { (*apps_)[i].note_deadline_miss(); }

  // Node faults, emulated the way the processes behave: a stopped firmware's frames wait in its
  // receive queue (the hub's, the kernel's) and are handled in order when it continues; a
  // killed one loses them; a restarted one starts from its vehicle file with a fresh lockstep
  // clock and hears only what is sent after it started.
  bool can_control() const { return true; }
  bool stop(std::size_t i) {
    state_[i] = NodeState::kStopped;
    return true;
  }
  void resume(std::size_t i) {
    state_[i] = NodeState::kRunning;
    serve(i);
  }
  void kill(std::size_t i) {
    state_[i] = NodeState::kKilled;
    discard(i);
  }
  bool restart(std::size_t i, std::string* error) {
    const Status st = (*apps_)[i].init(configs_[i]);
    if (st != Status::kOk) {
      *error = "firmware rejected its configuration: " + std::string(to_string(st));
      return false;
    }
    drivers_[i] = std::make_unique<LockstepDriver<VehiclePort>>((*apps_)[i], ports_[i]);
    discard(i);
    state_[i] = NodeState::kRunning;
    return true;
  }
  bool exited(std::size_t) { return false; }
  std::string how_ended(std::size_t) const { return ""; }

 private:
  // A frame held back by a broadcast_delay fault until `due`.
  struct Held {
    time_us due;
    std::size_t vehicle;
    can::CanFrame frame;
  };
  // A vehicle's port, with the test hook that may lose a frame the vehicle sends.
  struct VehiclePort {
    Bus::Port* port;
    const InProcessHooks* hooks;
    std::size_t vehicle;
    const time_us* now;
    const FaultPlan* const* faults;
    std::vector<Held>* held;
    time_us control_period;
    std::vector<can::CanFrame> reordered{};  // a broadcast held back until after the next
    hal::SendResult send(const can::CanFrame& f, std::uint64_t deadline_us) {
      const double t = static_cast<double>(*now) * 1e-6;
      if (hooks->drop_frame && hooks->drop_frame(vehicle, f, t)) {
        return hal::SendResult::kSent;  // lost on the wire
      }
      // The scenario's faults: broadcasts lost or duplicated (every frame of a transfer alike),
      // a silent interface sends nothing but its force command (which the fleet loop discards:
      // the lockstep simulator needs it to move on).
      if (*faults != nullptr) {
        if ((*faults)->bus_off(vehicle, t) && !is_kind(f, can::MessageKind::kForceCommand)) {
          return hal::SendResult::kSent;
        }
        if (is_kind(f, can::MessageKind::kTrajectory)) {
          const FaultPlan::BroadcastFate fate = (*faults)->peek_broadcast(vehicle, t);
          if (fate.copies == 0) return hal::SendResult::kSent;
          if (fate.after_next) {  // every frame of it, after the next broadcast's last frame
            for (int c = 0; c < fate.copies; ++c) reordered.push_back(f);
            return hal::SendResult::kSent;
          }
          const bool last = f.len > 0 && (f.data[f.len - 1] & can::kTailEnd) != 0;
          if (fate.delay > 0) {
            const time_us due = *now + fate.delay * control_period;
            for (int c = 0; c < fate.copies; ++c) held->push_back(Held{due, vehicle, f});
            if (last) {
              for (const can::CanFrame& g : reordered) held->push_back(Held{due, vehicle, g});
              reordered.clear();
            }
            return hal::SendResult::kSent;
          }
          if (last && !reordered.empty()) {
            if (fate.copies > 1) (void)port->send(f, deadline_us);
            const hal::SendResult r = port->send(f, deadline_us);
            for (const can::CanFrame& g : reordered) (void)port->send(g, deadline_us);
            reordered.clear();
            return r;
          }
          if (fate.copies > 1) (void)port->send(f, deadline_us);
        }
      }
      return port->send(f, deadline_us);
    }
    hal::RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us) {
      return port->receive(f, deadline_us);
    }
    bool set_filters(const hal::CanFilter* filters, std::size_t n) {
      return port->set_filters(filters, n);
    }
    hal::BusStats stats() const { return port->stats(); }
  };

  // Vehicle i handles what the bus holds for it (unless its firmware is stopped or killed);
  // true if there was anything.
  bool serve(std::size_t i) {
    if (state_[i] == NodeState::kStopped) return false;
    if (state_[i] == NodeState::kKilled) {
      discard(i);
      return false;
    }
    bool any = false;
    can::CanFrame f;
    while (ports_[i].receive(&f, 0) == hal::RecvResult::kFrame) {
      any = true;
      // A silent interface receives nothing but the lockstep trigger (the simulator's own
      // navigation frames are withheld by the fleet loop).
      if (faults_ != nullptr && faults_->bus_off(i, static_cast<double>(now_) * 1e-6) &&
          is_kind(f, can::MessageKind::kTrajectory)) {
        continue;
      }
      drivers_[i]->on_frame(f, 0);
    }
    return any;
  }
  void discard(std::size_t i) {
    can::CanFrame f;
    while (ports_[i].receive(&f, 0) == hal::RecvResult::kFrame) {
    }
  }

  std::unique_ptr<Bus> bus_;
  std::unique_ptr<std::vector<VehicleApp>> apps_;
  std::vector<AppConfig> configs_;
  std::vector<NodeState> state_;
  std::vector<VehiclePort> ports_;
  std::vector<std::unique_ptr<LockstepDriver<VehiclePort>>> drivers_;
  time_us now_ = 0;
  const FaultPlan* faults_ = nullptr;
  std::vector<Held> held_;
};

// The fleet loop's transport over a CAN bus: navigation and TimeSync frames out, force
// commands and status frames in.
template <class Bus, class Firmware>
class CanTransport final : public Transport {
  static_assert(hal::is_can_bus_v<Bus>, "CanTransport needs a HAL CAN bus (hal/bus_contract.hpp)");
  static constexpr bool kExternal = !Firmware::kInProcess;

 public:
  CanTransport(std::size_t n, Bus& bus, Firmware& fw, const CanSilOptions& opt, CanSilResult* res,
               std::vector<MissionUploadPart> upload)
      : n_(n),
        upload_(std::move(upload)),
        bus_(bus),
        fw_(fw),
        opt_(opt),
        res_(*res),
        enc_(opt.frame_mode),
        frames_(can::kMaxFramesPerTransfer),
        tau_hold_(n, Vec5d::Zero()),
        got_force_(n, false),
        node_(n, static_cast<std::uint8_t>(NodeState::kRunning)),
        announcing_(n, false),
        last_force_(n, kNoStamp) {
    if (!opt.log_path.empty() && !writer_.open(opt.log_path, opt.log_iface)) {
      throw std::runtime_error("cannot write " + opt.log_path);
    }
  }

  void start(const ReferencePath& reference) override {
    // Multi-process start-up: every firmware announces itself with a status frame; then the
    // leader reference goes out (which also ends the announcements) and the run starts clean.
    if (kExternal && opt_.wait_for_hello) wait_for_hello();
    // A route is part of each vehicle's configuration; only a helix has a broadcast message.
    if (reference.kind == PathKind::kHelix) {
      LeaderReference lr;
      lr.helix = reference.helix;
      send_all(enc_.encode(lr, frames_.data(), frames_.size()));
    }
    upload_mission();
    if (kExternal) {  // let announcements in flight arrive and be discarded
      const std::uint64_t until = mono_us() + 200000;
      can::CanFrame f;
      while (mono_us() < until) bus_.receive(&f, until);
    }
    decoders_.clear();
    for (std::size_t i = 0; i <= n_; ++i) decoders_.push_back(fresh_decoder());
    // Only force commands and status frames into the simulator's receive queue, unless the
    // log is to hold every frame on the bus (the vehicles' trajectories too).
    if (opt_.log_path.empty()) {
      const hal::CanFilter accept[] = {
          {can::can_id(can::MessageKind::kForceCommand, 0), 0x7F0},
          {can::can_id(can::MessageKind::kControllerStatus, 0), 0x7F0}};
      bus_.set_filters(accept, 2);
    }
  }

  void tick(std::uint64_t k, time_us t) override {
    now_ = t;
    for (const auto& [when, frame] : opt_.inject) {
      if (micros(when) == t || (k == 0 && when < 0)) send(frame);
    }
  }

  void deliver_nav(std::size_t i, const NavSolution& nav) override {
    const std::size_t c =
        enc_.encode(static_cast<std::uint8_t>(i), nav, frames_.data(), frames_.size());
    if (c == 0) {
      // A non-finite sample (an injected fault) cannot be encoded, as a navigation computer's
      // encoder must refuse it: nothing goes on the bus and the vehicle sees a dropout.
      if (!all_finite(nav.eta) || !all_finite(nav.nu)) return;
      throw std::runtime_error("navigation sample outside the catalogue range");
    }
    send_all(c);
  }

  void nav_done(time_us t) override { fw_.run(t); }
  void solver_caps(std::size_t i, std::uint16_t caps) override { fw_.solver_caps(i, caps); }
  void overrun(std::size_t i, time_us) override { fw_.overrun(i); }

  void control_step(time_us t, std::vector<StepOutcome>* out) override {
    step_of_stamp_[t] = res_.status.size();
    res_.status.emplace_back(n_);
    apply_node_faults(t);
    res_.node.push_back(node_);
    send_time_sync(t, kTimeSyncStep);
    fw_.set_faults(faults_);
    fw_.run(t);
    // The broadcasts of this step the faults took (counted once per vehicle and step).
    for (std::size_t i = 0; i < n_; ++i) (void)faults_->broadcast(i, static_cast<double>(t) * 1e-6);
    // Only a running firmware is waited for; one that does not answer within --step-timeout
    // (wall clock), or whose process ended, is declared dead and the run goes on without it.
    for (std::size_t i = 0; i < n_; ++i) got_force_[i] = !running(i);
    const std::uint64_t give_up = mono_us() + static_cast<std::uint64_t>(opt_.step_timeout_s * 1e6);
    for (;;) {
      bool all = true;
      for (bool g : got_force_) all = all && g;
      if (all) break;
      can::CanFrame f;
      if (bus_.receive(&f, kExternal ? mono_us() + 20000 : 0) == hal::RecvResult::kFrame) {
        handle(f);
        continue;
      }
      if (!kExternal) {
        throw std::runtime_error("t = " + std::to_string(static_cast<double>(t) * 1e-6) +
                                 " s: no force command from vehicle(s)" + missing(got_force_));
      }
      const bool late = mono_us() > give_up;
      for (std::size_t i = 0; i < n_; ++i) {
        if (got_force_[i]) continue;
        if (fw_.exited(i)) {
          declare_dead(i, "firmware process ended (" + fw_.how_ended(i) + ")");
        } else if (late) {
          fw_.kill(i);
          char buf[80];
          std::snprintf(buf, sizeof buf, "no force command within --step-timeout %g s: killed",
                        opt_.step_timeout_s);
          declare_dead(i, buf);
        } else {
          continue;
        }
        got_force_[i] = true;
      }
    }
    // In-process: the status frames are already queued behind the force commands.
    if (!kExternal) drain();
    // A firmware that is not running sends no command: its thruster controllers time out and
    // stop (zero force), as on a vehicle whose computer died; they do not hold the last one.
    for (std::size_t i = 0; i < n_; ++i) {
      if (!running(i)) {
        tau_hold_[i] = Vec5d::Zero();
        ++res_.nodes.missed_commands;
      }
      (*out)[i].tau_cmd = tau_hold_[i];
      if (running(i)) fw_.diagnostics(i, &(*out)[i].diag);
    }
    last_sync_ = t;
  }

  void finish(time_us) override {
    // A firmware still stopped is continued (it then handles its queue and the end flag).
    for (std::size_t i = 0; i < n_; ++i) {
      if (node_[i] == static_cast<std::uint8_t>(NodeState::kStopped)) fw_.resume(i);
    }
    // End of run: the firmware processes exit on this; collect the last status frames.
    send_time_sync(now_, kTimeSyncEnd);
    fw_.run(now_);
    if (kExternal) {
      const std::uint64_t until = mono_us() + 300000;
      can::CanFrame f;
      while (mono_us() < until) {
        if (bus_.receive(&f, until) == hal::RecvResult::kFrame) handle(f);
      }
    } else {
      drain();
    }
    for (const auto& d : decoders_) {
      for (std::size_t r = 0; r < res_.sim_drops.count.size(); ++r) {
        res_.sim_drops.count[r] += d->drops().count[r];
      }
    }
    res_.bus = bus_.stats();
  }

 private:
  // The scenario's mission (if it has a [path]) to every vehicle as MissionUpload parts, then
  // every vehicle's MissionAck: a refusal, or no answer within --hello-timeout, ends the run
  // with an error naming the vehicle (and the reason).
  void upload_mission() {
    if (upload_.empty()) return;
    for (const MissionUploadPart& p : upload_) {
      send_all(enc_.encode(p, frames_.data(), frames_.size()));
      if (!kExternal) fw_.run(now_);  // (the in-memory queues are served part by part)
    }
    std::vector<bool> answered(n_, false);
    can::Decoder acks;
    acks.listen_none();
    acks.listen(can::MessageKind::kMissionAck, 0xFFFF);
    const std::uint64_t give_up =
        mono_us() + static_cast<std::uint64_t>(opt_.hello_timeout_s * 1e6);
    std::size_t count = 0;
    while (count < n_) {
      can::CanFrame f;
      if (bus_.receive(&f, kExternal ? mono_us() + 20000 : 0) == hal::RecvResult::kFrame) {
        writer_.write(f, now_);
        ++res_.frames_received;
        if (!acks.accept(f, now_, &msg_) || msg_.type != can::DecodedType::kMissionAck) continue;
        const std::size_t v = msg_.vehicle;
        if (v >= n_ || msg_.ack.mission_id != kScenarioMissionId || answered[v]) continue;
        if (msg_.ack.state == MissionState::kRefused) {
          throw std::runtime_error(refusal_text(v, msg_.ack));
        }
        answered[v] = true;
        ++count;
        continue;
      }
      if (!kExternal || mono_us() > give_up) {
        throw std::runtime_error("no answer to the scenario's mission upload from vehicle(s)" +
                                 missing(answered));
      }
    }
  }

  static std::string missing(const std::vector<bool>& seen) {
    std::string who;
    for (std::size_t i = 0; i < seen.size(); ++i)
      if (!seen[i]) who += " " + std::to_string(i + 1);
    return who;
  }

  void send(const can::CanFrame& f) {
    fw_.set_time(now_);
    // Deadline 1 s: a full TX queue on the simulator's side is an error, not a wait forever.
    if (bus_.send(f, kExternal ? mono_us() + 1000000 : 0) != hal::SendResult::kSent) {
      throw std::runtime_error("simulator could not send a frame (bus full or down)");
    }
    writer_.write(f, now_);
    ++res_.frames_sent;
  }
  void send_all(std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) send(frames_[k]);
  }
  void send_time_sync(time_us t, std::uint8_t flags) {
    TimeSync ts;
    ts.time = t;
    ts.sequence = sequence_++;
    ts.flags = flags;
    send_all(enc_.encode(ts, frames_.data(), frames_.size()));
  }

  void handle(const can::CanFrame& f) {
    writer_.write(f, now_);
    ++res_.frames_received;
    can::MessageKind kind{};
    std::uint8_t sender = 0;
    const std::size_t d = can::classify_id(f.id, &kind, &sender) && sender < n_ ? sender : n_;
    // A restarted firmware announces itself with empty status frames until it hears the
    // simulator: not status reports (wait_hello() reads them).
    if (d < n_ && announcing_[d] && kind == can::MessageKind::kControllerStatus) return;
    if (!decoders_[d]->accept(f, now_, &msg_)) return;
    const std::size_t v = msg_.vehicle;
    if (v >= n_) return;
    if (msg_.type == can::DecodedType::kForce) {
      last_force_[v] = msg_.force.stamp;
      announcing_[v] = false;
      if (msg_.force.stamp == now_ && running(v)) {
        tau_hold_[v] = msg_.force.tau.template cast<double>();
        got_force_[v] = true;
      }
    } else if (msg_.type == can::DecodedType::kStatus) {
      const auto it = step_of_stamp_.find(msg_.status.stamp);
      if (it != step_of_stamp_.end() && it->second < res_.node.size() &&
          res_.node[it->second][v] == static_cast<std::uint8_t>(NodeState::kRunning)) {
        res_.status[it->second][v] = msg_.status;
      }
    }
  }

  static std::unique_ptr<can::Decoder> fresh_decoder() {
    auto d = std::make_unique<can::Decoder>();
    d->listen_none();
    d->listen(can::MessageKind::kForceCommand, 0xFFFF);
    d->listen(can::MessageKind::kControllerStatus, 0xFFFF);
    return d;
  }

  bool running(std::size_t i) const {
    return node_[i] == static_cast<std::uint8_t>(NodeState::kRunning);
  }
  void event(std::size_t i, const std::string& what) {
    res_.node_events.push_back(NodeEvent{static_cast<double>(now_) * 1e-6, i, what});
    if (opt_.log_nodes) {
      std::fprintf(stderr, "auv_can_sil: t = %.2f s: vehicle %zu: %s\n",
                   static_cast<double>(now_) * 1e-6, i + 1, what.c_str());
    }
  }
  void declare_dead(std::size_t i, const std::string& why) {
    node_[i] = kNodeDead;
    if (!res_.node.empty()) res_.node.back()[i] = kNodeDead;
    ++res_.nodes.deaths;
    event(i, why + "; the run goes on without it (zero force)");
  }
  // Waits (bounded) until vehicle i has sent a force command stamped `stamp`, handling every
  // frame meanwhile.
  bool wait_force(std::size_t i, time_us stamp, double timeout_s) {
    const std::uint64_t give_up = mono_us() + static_cast<std::uint64_t>(timeout_s * 1e6);
    while (last_force_[i] != stamp) {
      can::CanFrame f;
      if (bus_.receive(&f, kExternal ? mono_us() + 20000 : 0) == hal::RecvResult::kFrame) {
        handle(f);
      } else if (!kExternal || mono_us() > give_up || fw_.exited(i)) {
        return false;
      }
    }
    return true;
  }
  // Waits (bounded) for a restarted firmware's announcement.
  bool wait_hello(std::size_t i) {
    if (!kExternal) return true;
    announcing_[i] = true;
    auto hello = std::make_unique<can::Decoder>();
    const std::uint64_t give_up =
        mono_us() + static_cast<std::uint64_t>(opt_.hello_timeout_s * 1e6);
    for (;;) {
      can::CanFrame f;
      if (bus_.receive(&f, mono_us() + 20000) == hal::RecvResult::kFrame) {
        can::MessageKind kind{};
        std::uint8_t sender = 0;
        if (can::classify_id(f.id, &kind, &sender) && sender == i &&
            kind == can::MessageKind::kControllerStatus) {
          writer_.write(f, now_);
          ++res_.frames_received;
          if (hello->accept(f, 0, &msg_) && msg_.type == can::DecodedType::kStatus) return true;
        } else {
          handle(f);
        }
      } else if (mono_us() > give_up || fw_.exited(i)) {
        return false;
      }
    }
  }

  // The scenario's node faults at control instant t, before its TimeSync goes out, so that
  // every transport stops, kills and restarts a firmware at the same point of the exchange.
  void apply_node_faults(time_us t) {
    now_ = t;
    const double ts = static_cast<double>(t) * 1e-6;
    for (std::size_t i = 0; i < n_; ++i) {
      if (node_[i] == kNodeDead) continue;
      const NodeState want = faults_->node(i, ts);
      NodeState have = static_cast<NodeState>(node_[i]);
      if (want == have) continue;
      if (!fw_.can_control()) {
        throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                                 ": a node fault needs the simulator to own the firmware processes "
                                 "(auv_can_sil --spawn-firmware)");
      }
      if (have == NodeState::kKilled) {
        std::string error;
        decoders_[i] = fresh_decoder();
        if (!fw_.restart(i, &error) || !wait_hello(i)) {
          fw_.kill(i);
          declare_dead(i, "restart failed" + (error.empty() ? "" : ": " + error));
          continue;
        }
        ++res_.nodes.restarts;
        event(i, "firmware restarted (from its vehicle file)");
        // A restarted firmware's clock starts at 0, so it takes a TimeSync from mid-mission only
        // when a second one confirms it (Decoder::accept_sync): a plain sync at t goes out first
        // and this instant's step sync confirms it, so the firmware steps at t like the others.
        send_time_sync(t, 0);
        have = NodeState::kRunning;
      }
      if (have == NodeState::kRunning && want == NodeState::kStopped) {
        if (!fw_.stop(i)) {
          fw_.kill(i);
          declare_dead(i, "did not stop on SIGSTOP (" + fw_.how_ended(i) + ")");
          continue;
        }
        ++res_.nodes.stops;
        event(i, "firmware stopped (node_stop)");
      } else if (have == NodeState::kStopped && want == NodeState::kRunning) {
        fw_.resume(i);
        // It handles its backlog (every TimeSync it missed) before this instant's TimeSync.
        if (last_sync_ != kNoStamp && !wait_force(i, last_sync_, opt_.step_timeout_s)) {
          fw_.kill(i);
          declare_dead(i, "did not catch up after SIGCONT within --step-timeout");
          continue;
        }
        if (!kExternal) drain();
        ++res_.nodes.resumes;
        event(i, "firmware continued (SIGCONT)");
      } else if (want == NodeState::kKilled) {
        fw_.kill(i);
        if (have == NodeState::kStopped) {
          ++res_.nodes.watchdog_kills;
          event(i, "stopped longer than node_stop.grace: killed by the watchdog (SIGKILL)");
        } else {
          ++res_.nodes.kills;
          event(i, "firmware killed (node_kill, SIGKILL)");
        }
      }
      node_[i] = static_cast<std::uint8_t>(want);
    }
  }
  void drain() {
    can::CanFrame f;
    while (bus_.receive(&f, 0) == hal::RecvResult::kFrame) handle(f);
  }

  void wait_for_hello() {
    std::vector<bool> hello(n_, false);
    std::size_t seen = 0;
    const std::uint64_t give_up =
        mono_us() + static_cast<std::uint64_t>(opt_.hello_timeout_s * 1e6);
    can::Decoder hello_decoder;
    while (seen < n_) {
      if (mono_us() > give_up) {
        throw std::runtime_error("no firmware announced itself for vehicle(s)" + missing(hello));
      }
      can::CanFrame f;
      if (bus_.receive(&f, mono_us() + 50000) != hal::RecvResult::kFrame) continue;
      if (hello_decoder.accept(f, 0, &msg_) && msg_.type == can::DecodedType::kStatus &&
          msg_.vehicle < n_ && !hello[msg_.vehicle]) {
        hello[msg_.vehicle] = true;
        ++seen;
      }
    }
  }

  std::size_t n_;
  std::vector<MissionUploadPart> upload_;  // the scenario's mission (empty: none)
  Bus& bus_;
  Firmware& fw_;
  const CanSilOptions& opt_;
  CanSilResult& res_;
  hal::CandumpWriter writer_;
  can::Encoder enc_;
  // One decoder per sender (and one for ids outside the fleet): a restarted firmware starts its
  // transfer ids afresh, so its sessions are forgotten when it restarts.
  std::vector<std::unique_ptr<can::Decoder>> decoders_;
  std::vector<can::CanFrame> frames_;
  std::vector<Vec5d> tau_hold_;
  std::vector<bool> got_force_;
  static constexpr time_us kNoStamp = ~time_us{0};
  std::vector<std::uint8_t> node_;   // NodeState per vehicle, or kNodeDead
  std::vector<bool> announcing_;     // restarted, no force command from it yet
  std::vector<time_us> last_force_;  // stamp of the last force command from each vehicle
  time_us last_sync_ = kNoStamp;     // the last control instant's TimeSync
  std::map<time_us, std::size_t> step_of_stamp_;
  can::Decoded msg_;
  time_us now_ = 0;
  std::uint32_t sequence_ = 0;
};

template <class Bus, class Firmware>
CanSilResult run_over_can(const Scenario& s, Bus& bus, Firmware& fw, const CanSilOptions& opt) {
  CanSilResult res;
  std::vector<MissionUploadPart> upload = scenario_upload(s);
  if (opt.alter_upload) opt.alter_upload(&upload);
  CanTransport<Bus, Firmware> transport(s.vehicles.size(), bus, fw, opt, &res, std::move(upload));
  LoopOptions loop;
  loop.progress = opt.progress;
  loop.label = "CAN SIL";
  loop.drop_nav = opt.drop_nav;
  res.log = run_fleet(s, transport, loop, &res.faults);
  return res;
}

}  // namespace

AppConfig app_config(const Scenario& s, std::size_t i, can::FrameMode mode) {
  VehicleFileOptions file;
  file.frame_mode = mode;
  return vehicle_file_config(s, i, file).app;
}

template <class Bus>
CanSilResult run_can_sil(const Scenario& s, Bus& bus, const CanSilOptions& options) {
  ExternalFirmware elsewhere;
  elsewhere.processes = options.processes;
  return run_over_can(s, bus, elsewhere, options);
}
template CanSilResult run_can_sil(const Scenario&, hal::SocketCanBus&, const CanSilOptions&);
template CanSilResult run_can_sil(const Scenario&, hal::HubBus&, const CanSilOptions&);

CanSilResult run_can_sil_inprocess(const Scenario& s, const CanSilOptions& options,
                                   const InProcessHooks& hooks) {
  InProcessFirmware fw(s, options.frame_mode, hooks);
  CanSilResult r = run_over_can(s, fw.simulator_port(), fw, options);
  if (hooks.apps_out != nullptr) *hooks.apps_out = fw.apps();
  return r;
}

}  // namespace auv::sim
