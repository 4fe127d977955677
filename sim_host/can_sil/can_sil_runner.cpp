#include "sim_host/can_sil/can_sil_runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

#include "firmware/core/math.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "firmware/reference/helix.hpp"
#include "hal/clock.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/mem/mem_bus.hpp"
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

using SendFn = std::function<void(const can::CanFrame&, time_us)>;
using RecvFn = std::function<bool(can::CanFrame*, std::uint64_t deadline_us)>;  // false: none
using PumpFn = std::function<void(time_us)>;

struct Io {
  SendFn send;
  RecvFn receive;
  PumpFn pump;  // in-process: let the firmware run; multi-process: nothing
  bool external = false;
};

std::uint64_t mono_us() {
  return hal::MonotonicClock{}.now_us();
}

CanSilResult run_loop(const Scenario& s, const CanSilOptions& opt, Io& io) {
  const std::size_t n = s.vehicles.size();
  const Model5d nominal = make_model<double>(s.mass, s.linear_damping, s.quadratic_damping, 0.0);
  std::vector<Plant> plants;
  std::vector<Rng> nav_rng;
  for (std::size_t i = 0; i < n; ++i) {
    PlantState x0;
    x0.eta = s.vehicles[i].eta0;
    x0.nu = s.vehicles[i].nu0;
    plants.emplace_back(plant_spec(s, i), x0);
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

  CanSilResult res;
  RunLog& log = res.log;
  log.nu_max = s.nu_max;
  log.tau_max = s.tau_max;
  log.z_min = s.z_min;
  log.z_max = s.z_max;
  log.theta_max = s.theta_max;

  CandumpWriter writer;
  if (!opt.log_path.empty() && !writer.open(opt.log_path, opt.log_iface)) {
    throw std::runtime_error("cannot write " + opt.log_path);
  }
  can::Encoder enc(opt.frame_mode);
  auto decoder = std::make_unique<can::Decoder>();
  std::vector<can::CanFrame> frames(can::kMaxFramesPerTransfer);
  time_us now_us = 0;
  auto send_all = [&](std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) {
      io.send(frames[k], now_us);
      writer.write(frames[k], now_us);
      ++res.frames_sent;
    }
  };

  std::vector<Vec5d> tau_hold(n, Vec5d::Zero());
  std::vector<bool> got_force(n, false);
  std::map<time_us, std::size_t> step_of_stamp;
  can::Decoded msg;

  auto handle = [&](const can::CanFrame& f) {
    writer.write(f, now_us);
    ++res.frames_received;
    if (!decoder->accept(f, now_us, &msg)) return;
    if (msg.vehicle >= n) return;
    if (msg.type == can::DecodedType::kForce && msg.force.stamp == now_us) {
      tau_hold[msg.vehicle] = to_double(msg.force.tau);
      got_force[msg.vehicle] = true;
    } else if (msg.type == can::DecodedType::kStatus) {
      const auto it = step_of_stamp.find(msg.status.stamp);
      if (it != step_of_stamp.end()) res.status[it->second][msg.vehicle] = msg.status;
    }
  };

  // Multi-process start-up: every firmware announces itself with a status frame; then the
  // leader reference goes out (which also ends the announcements) and the run starts clean.
  if (io.external && opt.wait_for_hello) {
    std::vector<bool> hello(n, false);
    std::size_t seen = 0;
    const std::uint64_t give_up = mono_us() + static_cast<std::uint64_t>(opt.hello_timeout_s * 1e6);
    can::Decoder hello_decoder;
    while (seen < n) {
      can::CanFrame f;
      if (mono_us() > give_up) {
        std::string who;
        for (std::size_t i = 0; i < n; ++i)
          if (!hello[i]) who += " " + std::to_string(i + 1);
        throw std::runtime_error("no firmware announced itself for vehicle(s)" + who);
      }
      if (!io.receive(&f, mono_us() + 50000)) continue;
      if (hello_decoder.accept(f, 0, &msg) && msg.type == can::DecodedType::kStatus &&
          msg.vehicle < n && !hello[msg.vehicle]) {
        hello[msg.vehicle] = true;
        ++seen;
      }
    }
  }
  {
    LeaderReference lr;
    lr.helix = ref;
    send_all(enc.encode(lr, frames.data(), frames.size()));
    if (io.external) {  // let announcements in flight arrive and be discarded
      const std::uint64_t until = mono_us() + 200000;
      can::CanFrame f;
      while (mono_us() < until) io.receive(&f, until);
    }
  }
  decoder = std::make_unique<can::Decoder>();
  decoder->listen_none();
  decoder->listen(can::MessageKind::kForceCommand, 0xFFFF);
  decoder->listen(can::MessageKind::kControllerStatus, 0xFFFF);

  std::uint32_t sequence = 0;
  const auto wall_start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k <= total; ++k) {
    const double t = static_cast<double>(k) * s.plant_step;
    const time_us t_us = micros(t);
    now_us = t_us;
    for (const auto& [when, frame] : opt.inject) {
      if (micros(when) == t_us || (k == 0 && when < 0)) {
        io.send(frame, now_us);
        writer.write(frame, now_us);
        ++res.frames_sent;
      }
    }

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
        if (opt.drop_nav && opt.drop_nav(i, t)) continue;
        const std::size_t c =
            enc.encode(static_cast<std::uint8_t>(i), nav, frames.data(), frames.size());
        if (c == 0) throw std::runtime_error("navigation sample outside the catalogue range");
        send_all(c);
      }
      if (k % ctrl_every != 0) io.pump(t_us);
    }

    if (k % ctrl_every == 0) {
      const std::size_t step_index = log.t.size();
      step_of_stamp[t_us] = step_index;
      res.status.emplace_back(n);
      TimeSync ts;
      ts.time = t_us;
      ts.sequence = sequence++;
      ts.flags = kTimeSyncStep;
      send_all(enc.encode(ts, frames.data(), frames.size()));
      io.pump(t_us);
      std::fill(got_force.begin(), got_force.end(), false);
      const std::uint64_t give_up =
          mono_us() + static_cast<std::uint64_t>(opt.step_timeout_s * 1e6);
      for (;;) {
        bool all = true;
        for (bool g : got_force) all = all && g;
        if (all) break;
        can::CanFrame f;
        if (io.receive(&f, io.external ? mono_us() + 20000 : 0)) {
          handle(f);
          continue;
        }
        if (!io.external || mono_us() > give_up) {
          std::string who;
          for (std::size_t i = 0; i < n; ++i)
            if (!got_force[i]) who += " " + std::to_string(i + 1);
          throw std::runtime_error("t = " + std::to_string(t) +
                                   " s: no force command from vehicle(s)" + who);
        }
      }
      // In-process: the status frames are already queued behind the force commands.
      if (!io.external) {
        can::CanFrame f;
        while (io.receive(&f, 0)) handle(f);
      }

      std::vector<VehicleSample> row(n);
      const ReferenceSample r = helix_reference(ref, static_cast<real_t>(t));
      for (std::size_t i = 0; i < n; ++i) {
        VehicleSample& v = row[i];
        const PlantState& x = plants[i].state();
        v.eta = x.eta;
        v.nu = x.nu;
        v.tau_cmd = tau_hold[i];
        v.tau_applied = plants[i].saturate(tau_hold[i]);
        v.eta_ref = to_double(r.eta) + s.vehicles[i].offset;
        v.eta_error = x.eta - v.eta_ref;
        v.eta_error[kTheta] = std::remainder(v.eta_error[kTheta], 2.0 * M_PI);
        v.eta_error[kPsi] = std::remainder(v.eta_error[kPsi], 2.0 * M_PI);
        v.position_error = v.eta_error.head<3>().norm();
        v.tau_d_true = plants[i].lumped_disturbance(nominal, t, v.tau_applied);
        v.diag = StepDiagnostics{};
      }
      log.t.push_back(t);
      log.steps.push_back(std::move(row));
      if (opt.progress && std::chrono::steady_clock::now() - wall_start > std::chrono::seconds(1)) {
        std::fprintf(stderr, "\r  CAN SIL t = %6.1f / %.0f s", t, s.duration);
      }
    }
    if (k == total) break;
    for (std::size_t i = 0; i < n; ++i) plants[i].step(t, s.plant_step, tau_hold[i]);
  }
  if (opt.progress) std::fprintf(stderr, "\r%60s\r", "");

  // End of run: the firmware processes exit on this; collect the last status frames.
  TimeSync end;
  end.time = now_us;
  end.sequence = sequence++;
  end.flags = kTimeSyncEnd;
  send_all(enc.encode(end, frames.data(), frames.size()));
  io.pump(now_us);
  if (io.external) {
    const std::uint64_t until = mono_us() + 300000;
    can::CanFrame f;
    while (mono_us() < until) {
      if (io.receive(&f, until)) handle(f);
    }
  } else {
    can::CanFrame f;
    while (io.receive(&f, 0)) handle(f);
  }
  res.sim_drops = decoder->drops();
  return res;
}

}  // namespace

AppConfig app_config(const Scenario& s, std::size_t i, can::FrameMode mode) {
  AppConfig a;
  a.controller = controller_config(s, i);
  a.frame_mode = mode;
  a.nav_timeout = 5 * a.controller.nav_period;
  a.neighbour_timeout = 5 * a.controller.control_period;
  a.recovery_hold = 5 * a.controller.control_period;
  a.autostart = true;
  return a;
}

CanSilResult run_can_sil(const Scenario& s, HostBus& bus, const CanSilOptions& options) {
  Io io;
  io.external = true;
  io.send = [&](const can::CanFrame& f, time_us) {
    // Deadline 1 s: a full TX queue on the simulator's side is an error, not a wait forever.
    if (bus.send(f, mono_us() + 1000000) != hal::SendResult::kSent) {
      throw std::runtime_error("simulator could not send a frame (bus full or down)");
    }
  };
  io.receive = [&](can::CanFrame* f, std::uint64_t deadline) {
    return bus.receive(f, deadline) == hal::RecvResult::kFrame;
  };
  io.pump = [](time_us) {};
  return run_loop(s, options, io);
}

CanSilResult run_can_sil_inprocess(const Scenario& s, const CanSilOptions& options,
                                   const InProcessHooks& hooks) {
  const std::size_t n = s.vehicles.size();
  using Bus = hal::MemBus<kMaxVehicles + 1, 4096>;
  auto bus = std::make_unique<Bus>();
  auto apps = std::make_unique<std::vector<VehicleApp>>(n);
  std::vector<hal::LockstepClock> clocks(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Status st = (*apps)[i].init(app_config(s, i, options.frame_mode));
    if (st != Status::kOk) {
      throw std::runtime_error("vehicle " + std::to_string(i + 1) +
                               ": firmware rejected its configuration: " + to_string(st));
    }
  }
  Bus::Port& sim_port = bus->port(n);
  Io io;
  io.send = [&](const can::CanFrame& f, time_us t) {
    bus->set_time(t);
    sim_port.send(f, 0);
  };
  io.receive = [&](can::CanFrame* f, std::uint64_t) {
    return sim_port.receive(f, 0) == hal::RecvResult::kFrame;
  };
  io.pump = [&](time_us t) {
    bus->set_time(t);
    for (std::size_t i = 0; i < n; ++i) {
      VehicleApp& app = (*apps)[i];
      Bus::Port& port = bus->port(i);
      can::CanFrame f;
      while (port.receive(&f, 0) == hal::RecvResult::kFrame) {
        app.on_frame(f, clocks[i].now_us());
        time_us step_t = 0;
        if (app.take_step_request(&step_t)) {
          clocks[i].advance_to(step_t);
          app.step(step_t);
          for (std::size_t k = 0; k < app.outbox_size(); ++k) {
            const can::CanFrame& out = app.outbox()[k];
            if (hooks.drop_frame && hooks.drop_frame(i, out, static_cast<double>(t) * 1e-6))
              continue;
            port.send(out, 0);
          }
          app.clear_outbox();
        }
      }
    }
  };
  CanSilResult r = run_loop(s, options, io);
  if (hooks.apps_out != nullptr) *hooks.apps_out = *apps;
  return r;
}

}  // namespace auv::sim
