#include "sim_host/can_sil/can_sil_runner.hpp"

#include <map>
#include <memory>
#include <stdexcept>

#include "firmware/app/lockstep_driver.hpp"
#include "firmware/core/math.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "hal/bus_contract.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/mem/mem_bus.hpp"
#include "sim_host/can_sil/vehicle_file.hpp"
#include "sim_host/runner/fleet_loop.hpp"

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
// simulator waits for its frames on the wall clock.
struct ExternalFirmware {
  static constexpr bool kInProcess = false;
  void set_faults(const FaultPlan*) {}  // (between processes the bus is not ours to filter)
  void set_time(time_us) {}
  void run(time_us) {}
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
    for (std::size_t i = 0; i < n; ++i) {
      const Status st = (*apps_)[i].init(app_config(s, i, mode));
      if (st != Status::kOk) {
        throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                                 ": firmware rejected its configuration: " + to_string(st));
      }
      ports_.push_back(VehiclePort{&bus_->port(i), &hooks, i, &now_, &faults_, &held_,
                                   micros(s.control_period)});
      drivers_.emplace_back((*apps_)[i], ports_.back());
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
    for (std::size_t i = 0; i < ports_.size(); ++i) {
      can::CanFrame f;
      while (ports_[i].receive(&f, 0) == hal::RecvResult::kFrame) {
        // A silent interface receives nothing but the lockstep trigger (the simulator's own
        // navigation frames are withheld by the fleet loop).
        if (faults_ != nullptr && faults_->bus_off(i, static_cast<double>(t) * 1e-6) &&
            is_kind(f, can::MessageKind::kTrajectory)) {
          continue;
        }
        drivers_[i].on_frame(f, 0);
      }
    }
  }
  const std::vector<VehicleApp>& apps() const { return *apps_; }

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
          if (fate.delay > 0) {
            for (int c = 0; c < fate.copies; ++c) {
              held->push_back(Held{*now + fate.delay * control_period, vehicle, f});
            }
            return hal::SendResult::kSent;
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

  std::unique_ptr<Bus> bus_;
  std::unique_ptr<std::vector<VehicleApp>> apps_;
  std::vector<VehiclePort> ports_;
  std::vector<LockstepDriver<VehiclePort>> drivers_;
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
  CanTransport(std::size_t n, Bus& bus, Firmware& fw, const CanSilOptions& opt, CanSilResult* res)
      : n_(n),
        bus_(bus),
        fw_(fw),
        opt_(opt),
        res_(*res),
        enc_(opt.frame_mode),
        decoder_(std::make_unique<can::Decoder>()),
        frames_(can::kMaxFramesPerTransfer),
        tau_hold_(n, Vec5d::Zero()),
        got_force_(n, false) {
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
    if (kExternal) {  // let announcements in flight arrive and be discarded
      const std::uint64_t until = mono_us() + 200000;
      can::CanFrame f;
      while (mono_us() < until) bus_.receive(&f, until);
    }
    decoder_ = std::make_unique<can::Decoder>();
    decoder_->listen_none();
    decoder_->listen(can::MessageKind::kForceCommand, 0xFFFF);
    decoder_->listen(can::MessageKind::kControllerStatus, 0xFFFF);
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

  void control_step(time_us t, std::vector<StepOutcome>* out) override {
    step_of_stamp_[t] = res_.status.size();
    res_.status.emplace_back(n_);
    send_time_sync(t, kTimeSyncStep);
    fw_.set_faults(faults_);
    fw_.run(t);
    // The broadcasts of this step the faults took (counted once per vehicle and step).
    for (std::size_t i = 0; i < n_; ++i) (void)faults_->broadcast(i, static_cast<double>(t) * 1e-6);
    std::fill(got_force_.begin(), got_force_.end(), false);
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
      if (!kExternal || mono_us() > give_up) {
        throw std::runtime_error("t = " + std::to_string(static_cast<double>(t) * 1e-6) +
                                 " s: no force command from vehicle(s)" + missing(got_force_));
      }
    }
    // In-process: the status frames are already queued behind the force commands.
    if (!kExternal) drain();
    for (std::size_t i = 0; i < n_; ++i) (*out)[i].tau_cmd = tau_hold_[i];
  }

  void finish(time_us) override {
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
    res_.sim_drops = decoder_->drops();
    res_.bus = bus_.stats();
  }

 private:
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
    if (!decoder_->accept(f, now_, &msg_)) return;
    if (msg_.vehicle >= n_) return;
    if (msg_.type == can::DecodedType::kForce && msg_.force.stamp == now_) {
      tau_hold_[msg_.vehicle] = msg_.force.tau.template cast<double>();
      got_force_[msg_.vehicle] = true;
    } else if (msg_.type == can::DecodedType::kStatus) {
      const auto it = step_of_stamp_.find(msg_.status.stamp);
      if (it != step_of_stamp_.end()) res_.status[it->second][msg_.vehicle] = msg_.status;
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
  Bus& bus_;
  Firmware& fw_;
  const CanSilOptions& opt_;
  CanSilResult& res_;
  hal::CandumpWriter writer_;
  can::Encoder enc_;
  std::unique_ptr<can::Decoder> decoder_;
  std::vector<can::CanFrame> frames_;
  std::vector<Vec5d> tau_hold_;
  std::vector<bool> got_force_;
  std::map<time_us, std::size_t> step_of_stamp_;
  can::Decoded msg_;
  time_us now_ = 0;
  std::uint32_t sequence_ = 0;
};

template <class Bus, class Firmware>
CanSilResult run_over_can(const Scenario& s, Bus& bus, Firmware& fw, const CanSilOptions& opt) {
  CanSilResult res;
  CanTransport<Bus, Firmware> transport(s.vehicles.size(), bus, fw, opt, &res);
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
