// auv_fw: the vehicle program on a Linux vehicle computer. It links the controller core, the
// HAL's Linux backends and the vehicle configuration reader, nothing of the simulator: the
// vehicle learns who it is and how it is tuned from its configuration file, and everything else
// (navigation, the leader reference, mission time, neighbours' plans) from CAN frames.
//
//   auv_fw --config /etc/auv-fw/vehicle.toml            the service: periodic loop on can.interface
//   auv_fw --config /etc/auv-fw/vehicle.toml --check    check the file and the interface, exit
//   auv_fw --config vehicle2.toml --lockstep            SIL: step on the simulator's TimeSync
//   auv_fw --config vehicle2.toml --lockstep --bus hub:sil0   userspace bus (no kernel CAN)
//   auv_fw --config vehicle1.toml --replay run.log --out-log fw1.log
//
// Start-up order: configuration file, controller init, CAN interface check, bus open, real-time
// settings ([realtime]), systemd notification socket; any failure is one line naming what and
// why and a non-zero exit before a frame is sent. Then READY=1 and the loop.
//
// Free-running loop (firmware/linux/rt_loop.hpp): control steps on absolute CLOCK_MONOTONIC
// deadlines at h = timing.control_period; between deadlines the program waits on the bus for
// frames. Overrun policy: a step that ends after the next deadline is counted (the status
// message's deadline_misses), the missed periods are skipped, never run back to back. The
// systemd watchdog is kicked after completed steps only. Mission time comes from TimeSync.
//
// Lockstep: steps only when the simulator's TimeSync frame (step flag) says so, at its time;
// exits on the TimeSync end flag.
//
// SIGTERM / SIGINT: the app is put in safe mode (the ModeCommand a mission computer would send),
// steps once, so that its zero force command goes out through its own command checks and
// encoder, then STOPPING=1, a summary line with every drop counter on stderr, exit 0.
//
// Exit status: 0 done or stopped; 1 bus failure or idle timeout at run time; 2 bad command line
// or configuration; 3 CAN interface missing, down, of the wrong kind, or not openable; 4 the
// real-time settings or the systemd socket could not be applied.
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/app_driver.hpp"
#include "firmware/app/lockstep_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "firmware/linux/can_interface_check.hpp"
#include "firmware/linux/config_file.hpp"
#include "firmware/linux/rt_loop.hpp"
#include "firmware/linux/sd_notify.hpp"
#include "firmware/linux/stop_signal.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "hal/bus_contract.hpp"
#include "hal/linux/bus_spec.hpp"
#include "hal/linux/candump_log.hpp"
#include "hal/linux/linux_clock.hpp"

namespace {

constexpr int kExitRuntime = 1;
constexpr int kExitConfig = 2;
constexpr int kExitInterface = 3;
constexpr int kExitSetup = 4;

std::uint64_t mono_now() {
  return auv::hal::MonotonicClock{}.now_us();
}

struct Options {
  std::string config = "/etc/auv-fw/vehicle.toml";
  bool check = false;
  std::string bus;  // "" = socketcan:<can.interface>
  bool lockstep = false;
  double duration = -1;
  std::string replay;
  std::string out_log;
  double idle_exit = 30.0;
  bool quiet = false;
};

// What the loop did, for the summary line.
struct RunInfo {
  auv::rt::LoopStats loop{};
  std::uint64_t watchdog_kicks = 0;
  int stop_signal = 0;
  auv::hal::BusStats bus{};
};

void print_summary(const auv::VehicleApp& app, int vehicle, const RunInfo& info) {
  const auv::can::DropCounters& d = app.decoder().drops();
  std::string drops;
  for (std::size_t r = 0; r < static_cast<std::size_t>(auv::can::DropReason::kCount); ++r) {
    drops += " ";
    drops += auv::can::drop_reason_name(static_cast<auv::can::DropReason>(r));
    drops += "=" + std::to_string(d.count[r]);
  }
  const auv::AppCounters& c = app.counters();
  std::fprintf(stderr,
               "auv_fw vehicle %d: mode=%s steps=%u fallback_steps=%u safe_steps=%u nav_rx=%u "
               "traj_rx=%u deadline_misses=%u missed_periods=%llu max_late_us=%llu "
               "watchdog_kicks=%llu tx_timeouts=%u tx_errors=%u control_us(min/mean/max)=%u/%u/%u "
               "stop_signal=%d dropped:%s\n",
               vehicle, auv::mode_name(app.mode()), c.steps, c.fallback_steps, c.safe_steps,
               c.nav_rx, c.traj_rx, c.deadline_misses,
               static_cast<unsigned long long>(info.loop.missed_periods),
               static_cast<unsigned long long>(info.loop.max_lateness_ns / 1000),
               static_cast<unsigned long long>(info.watchdog_kicks), c.tx_timeouts, c.tx_errors,
               app.control_perf().min_us, app.control_perf().mean_us(), app.control_perf().max_us,
               info.stop_signal, drops.c_str());
}

// The bus backend's counters: a receive queue that overflowed (rx_overflow) lost frames.
void print_bus(const auv::hal::BusStats& b, int vehicle) {
  std::fprintf(stderr, "auv_fw vehicle %d bus: tx=%llu rx=%llu tx_timeout=%llu rx_overflow=%llu\n",
               vehicle, static_cast<unsigned long long>(b.tx),
               static_cast<unsigned long long>(b.rx), static_cast<unsigned long long>(b.tx_timeout),
               static_cast<unsigned long long>(b.rx_overflow));
}

// Writes every frame the firmware sends into the --out-log file (a LockstepDriver tap).
void log_sent(void* log, const auv::can::CanFrame& f, auv::time_us t) {
  static_cast<auv::hal::CandumpWriter*>(log)->write(f, t);
}

// Replay has no bus: what the firmware sends goes only to the --out-log file.
struct NoBus {
  auv::hal::SendResult send(const auv::can::CanFrame&, std::uint64_t) {
    return auv::hal::SendResult::kSent;
  }
  auv::hal::RecvResult receive(auv::can::CanFrame*, std::uint64_t) {
    return auv::hal::RecvResult::kTimeout;
  }
  bool set_filters(const auv::hal::CanFilter*, std::size_t) { return true; }
  auv::hal::BusStats stats() const { return {}; }
};

// Safe stop: the app is commanded into safe mode as the mission computer would command it and
// steps once at t, so the zero force command it sends passes its own checks and encoder (and
// continues its transfer ids, which receivers check for repeats).
template <class Bus>
void stop_safely(auv::VehicleApp& app, Bus& bus, auv::time_us t, auv::hal::CandumpWriter* log) {
  auv::can::Encoder enc(app.config().frame_mode);
  auv::ModeCommand safe;
  safe.mode = auv::VehicleMode::kSafe;
  auv::can::CanFrame frames[auv::can::kMaxFramesPerTransfer];
  const std::size_t n = enc.encode(app.config().controller.vehicle_index, safe, frames,
                                   auv::can::kMaxFramesPerTransfer);
  for (std::size_t k = 0; k < n; ++k) app.on_frame(frames[k], t);
  app.step(t);
  if (log != nullptr) {
    for (std::size_t k = 0; k < app.outbox_size(); ++k) log_sent(log, app.outbox()[k], t);
  }
  auv::flush_outbox(app, bus, mono_now() + 50000);
}

// Mission time of the free-running loop: monotonic time since start, shifted by the latest
// TimeSync from the mission computer.
struct MissionClock {
  std::uint64_t start_us = 0;
  std::int64_t offset_us = 0;
  auv::time_us at(std::uint64_t mono_us) const {
    return static_cast<auv::time_us>(static_cast<std::int64_t>(mono_us - start_us) + offset_us);
  }
};

// The clock of run_periodic() for the vehicle loop: "sleeping" until a deadline is waiting on
// the bus for frames (each handed to the app at its mission time), then an exact absolute
// clock_nanosleep for the last millisecond (the bus wait is poll()ed in milliseconds).
template <class Bus>
struct BusWaitClock {
  Bus* bus;
  auv::VehicleApp* app;
  MissionClock* mission;
  bool* bus_failed;

  std::uint64_t now() const { return auv::rt::monotonic_ns(); }
  bool sleep_until(std::uint64_t deadline_ns) const {
    const std::uint64_t deadline_us = deadline_ns / 1000;
    while (!*bus_failed && !auv::rt::stop_requested() && mono_now() + 1000 < deadline_us) {
      auv::can::CanFrame f;
      const auv::hal::RecvResult r = bus->receive(&f, deadline_us - 1000);
      if (r == auv::hal::RecvResult::kError) {
        *bus_failed = true;  // the step reports it and ends the loop
        break;
      }
      if (r != auv::hal::RecvResult::kFrame) continue;
      app->on_frame(f, mission->at(mono_now()));
      auv::time_us sync = 0;
      if (app->take_sync(&sync)) {
        mission->offset_us = static_cast<std::int64_t>(sync) -
                             static_cast<std::int64_t>(mono_now() - mission->start_us);
      }
    }
    if (auv::rt::stop_requested()) return false;
    if (*bus_failed) return true;
    return auv::rt::sleep_until_ns(deadline_ns);
  }
};

template <class Bus>
int run_periodic_loop(Bus& bus, auv::VehicleApp& app, const Options& o, auv::rt::SdNotifier& sd,
                      auv::hal::CandumpWriter* out_log, RunInfo* info) {
  const int vehicle = app.config().controller.vehicle_index + 1;
  const std::uint64_t h_us = app.config().controller.control_period;
  MissionClock mission{mono_now(), 0};
  bool bus_failed = false;
  auv::time_us last_t = 0;
  const BusWaitClock<Bus> clock{&bus, &app, &mission, &bus_failed};
  info->loop = auv::rt::run_periodic(
      clock, h_us * 1000, auv::rt::stop_flag(),
      [&](std::uint64_t deadline_ns) {
        if (bus_failed) return false;
        const auv::time_us t = mission.at(deadline_ns / 1000);
        app.step(t);
        last_t = t;
        if (out_log != nullptr) {
          for (std::size_t k = 0; k < app.outbox_size(); ++k) log_sent(out_log, app.outbox()[k], t);
        }
        auv::flush_outbox(app, bus, mono_now() + h_us / 2);
        return !(o.duration > 0 &&
                 static_cast<double>(mono_now() - mission.start_us) > o.duration * 1e6);
      },
      [&](std::uint64_t) { app.note_deadline_miss(); }, [&] { sd.kick_watchdog(mono_now()); });
  info->watchdog_kicks = sd.watchdog_kicks();
  if (bus_failed) {
    std::fprintf(stderr, "auv_fw vehicle %d: bus error, exiting\n", vehicle);
    return kExitRuntime;
  }
  if (auv::rt::stop_requested()) stop_safely(app, bus, last_t, out_log);
  return 0;
}

template <class Bus>
int run_lockstep_loop(Bus& bus, auv::VehicleApp& app, const Options& o, auv::rt::SdNotifier& sd,
                      auv::hal::CandumpWriter* out_log, RunInfo* info) {
  const int vehicle = app.config().controller.vehicle_index + 1;
  const auto v = app.config().controller.vehicle_index;
  auv::LockstepDriver<Bus> driver(app, bus);
  if (out_log != nullptr) driver.set_tap(&log_sent, out_log);
  // Announce ourselves (a status frame) until the simulator talks to us.
  auv::can::Encoder hello_enc(app.config().frame_mode);
  std::uint64_t next_hello = 0;
  bool sim_heard = false;
  std::uint64_t last_rx = mono_now();
  while (!auv::rt::stop_requested() && !app.end_requested()) {
    if (!sim_heard && mono_now() >= next_hello) {
      auv::ControllerStatusMsg hello;
      auv::can::CanFrame frames[16];
      const std::size_t n = hello_enc.encode(v, hello, frames, 16);
      for (std::size_t k = 0; k < n; ++k) bus.send(frames[k], mono_now() + 50000);
      next_hello = mono_now() + 200000;
    }
    auv::can::CanFrame f;
    const auv::hal::RecvResult r = bus.receive(&f, mono_now() + (sim_heard ? 1000000 : 50000));
    if (r == auv::hal::RecvResult::kError) {
      if (auv::rt::stop_requested()) break;
      std::fprintf(stderr, "auv_fw vehicle %d: bus error, exiting\n", vehicle);
      return kExitRuntime;
    }
    if (r == auv::hal::RecvResult::kTimeout) {
      if (static_cast<double>(mono_now() - last_rx) > o.idle_exit * 1e6) {
        std::fprintf(stderr, "auv_fw vehicle %d: no frames for %.0f s, exiting\n", vehicle,
                     o.idle_exit);
        return kExitRuntime;
      }
      continue;
    }
    last_rx = mono_now();
    if (f.id == auv::can::can_id(auv::can::MessageKind::kTimeSync, 0) ||
        f.id == auv::can::can_id(auv::can::MessageKind::kLeaderReference, 0)) {
      sim_heard = true;
    }
    if (driver.on_frame(f, mono_now() + 50000)) {
      ++info->loop.steps;
      sd.kick_watchdog(mono_now());
    }
  }
  info->watchdog_kicks = sd.watchdog_kicks();
  if (auv::rt::stop_requested()) stop_safely(app, bus, driver.now_us(), out_log);
  return 0;
}

int fail(int code, const std::string& what) {
  std::fprintf(stderr, "auv_fw: error: %s\n", what.c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "auv_fw: AUV formation controller for one vehicle on Linux (see auv_fw(1), "
      "docs/deploy.md)"};
  Options o;
  cli.add_option("-c,--config", o.config, "Vehicle configuration file (TOML)")
      ->capture_default_str();
  cli.add_flag("--check", o.check,
               "Check the configuration and the CAN interface, print the result and exit");
  cli.add_option("-b,--bus", o.bus,
                 "Override can.interface: socketcan:IFACE, or hub:NAME (userspace bus, tests)");
  cli.add_flag("--lockstep", o.lockstep, "Step on the simulator's TimeSync frames (SIL)");
  cli.add_option("--duration", o.duration, "Free-running: stop after this long (s)");
  cli.add_option("--replay", o.replay, "Replay a candump -l log instead of opening a bus");
  cli.add_option("--out-log", o.out_log, "Write every frame this firmware sends (candump -l)");
  cli.add_option("--idle-exit", o.idle_exit, "Lockstep: exit after this long without frames (s)")
      ->capture_default_str();
  cli.add_flag("-q,--quiet", o.quiet, "No summary line");
  CLI11_PARSE(cli, argc, argv);

  // 1. The configuration file: a bad file names file, line, field and what was expected.
  auto cfg = std::make_unique<auv::config::VehicleConfig>();
  auv::config::ConfigError error;
  if (!auv::config::load_vehicle_config(o.config.c_str(), cfg.get(), &error)) {
    return fail(kExitConfig, error.message);
  }
  const int vehicle = cfg->vehicle_number;
  cfg->app.perf_clock = &mono_now;
  auto app = std::make_unique<auv::VehicleApp>();  // large: not on the stack
  const auv::Status st = app->init(cfg->app);
  if (st != auv::Status::kOk) {
    return fail(kExitConfig, o.config + ": the controller refuses this configuration (" +
                                 auv::to_string(st) + ")");
  }

  auv::hal::CandumpWriter out_log;
  if (!o.out_log.empty() && !out_log.open(o.out_log, cfg->can.interface)) {
    return fail(kExitConfig, "--out-log: cannot write " + o.out_log);
  }
  RunInfo info;
  if (!o.replay.empty()) {
    std::vector<auv::hal::LogRecord> records;
    try {
      records = auv::hal::read_candump_file(o.replay);
    } catch (const std::exception& e) {
      return fail(kExitConfig, e.what());
    }
    NoBus none;
    auv::LockstepDriver<NoBus> driver(*app, none);
    driver.set_tap(&log_sent, &out_log);
    for (const auv::hal::LogRecord& r : records) driver.on_frame(r.frame, 0);
    if (!o.quiet) print_summary(*app, vehicle, info);
    return 0;
  }

  // 2. The bus: the configured interface (or --bus), which must exist, be up and match the mode.
  auv::hal::BusSpec spec;
  std::string bus_error;
  if (o.bus.empty()) {
    spec.name = cfg->can.interface;
  } else if (!auv::hal::parse_bus_spec(o.bus, &spec, &bus_error)) {
    return fail(kExitConfig, "--bus: " + bus_error);
  }
  char msg[512];
  if (spec.kind == auv::hal::BusKind::kSocketCan) {
    auv::config::CanSettings can = cfg->can;
    if (spec.name.size() > auv::config::kMaxInterfaceName) {
      return fail(kExitConfig, "--bus: interface name '" + spec.name + "' is too long");
    }
    std::snprintf(can.interface, sizeof can.interface, "%s", spec.name.c_str());
    if (!auv::config::check_can_interface(can, msg, sizeof msg)) {
      return fail(kExitInterface, (o.bus.empty() ? o.config : "--bus " + o.bus) + ": " + msg);
    }
  }
  if (o.check) {
    std::printf(
        "auv_fw: %s: vehicle %d of %d, scheme %s, %s on %s: configuration OK\n", o.config.c_str(),
        vehicle, cfg->fleet_size, auv::scheme_name(cfg->app.controller.scheme),
        cfg->can.mode == auv::can::FrameMode::kFd ? "CAN FD" : "classic CAN", spec.name.c_str());
    return 0;
  }

  if (!auv::rt::install_stop_handlers(msg, sizeof msg)) return fail(kExitSetup, msg);
  signal(SIGPIPE, SIG_IGN);
  int rc = 0;
  bool ran = false;
  const bool fd_frames = cfg->can.mode == auv::can::FrameMode::kFd;
  const bool opened = auv::hal::open_bus(spec, fd_frames, 5000000, &bus_error, [&](auto& bus) {
    // 3. Real-time settings and the systemd socket, after init and the bus, before the loop.
    auv::rt::RtSettings rt;
    rt.priority = cfg->realtime.priority;
    rt.cpu = cfg->realtime.cpu;
    rt.lock_memory = cfg->realtime.lock_memory;
    if (!auv::rt::apply_realtime(rt, msg, sizeof msg)) {
      rc = fail(kExitSetup, o.config + ": [realtime]: " + msg);
      return;
    }
    auv::rt::SdNotifier sd;
    if (!sd.open_from_environment(msg, sizeof msg)) {
      rc = fail(kExitSetup, std::string("systemd notification: ") + msg);
      return;
    }
    sd.ready();
    ran = true;
    rc = o.lockstep
             ? run_lockstep_loop(bus, *app, o, sd, out_log.is_open() ? &out_log : nullptr, &info)
             : run_periodic_loop(bus, *app, o, sd, out_log.is_open() ? &out_log : nullptr, &info);
    info.bus = bus.stats();
    sd.stopping();
  });
  if (!opened) return fail(kExitInterface, bus_error);
  info.stop_signal = auv::rt::stop_signal();
  if (ran && (!o.quiet || rc != 0)) {
    print_summary(*app, vehicle, info);
    print_bus(info.bus, vehicle);
  }
  return rc;
}
