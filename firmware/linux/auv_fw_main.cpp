// auv_fw: the vehicle program on a Linux vehicle computer (or one process per vehicle in the
// multi-process SIL). The only firmware/ file that uses OS headers, together with the HAL's
// Linux backends.
//
//   auv_fw --scenario S.toml --vehicle 2 --bus socketcan:vcan0 --lockstep
//   auv_fw --scenario S.toml --vehicle 2 --bus hub:sil0 --lockstep       (no kernel CAN)
//   auv_fw --scenario S.toml --vehicle 2 --bus socketcan:can0 --mlockall --sched-fifo 80
//   auv_fw --scenario S.toml --vehicle 2 --replay run.log --out-log fw2.log
//
// Lockstep: steps only when the simulator's TimeSync frame (step flag) says so, at its time;
// exits on the TimeSync end flag. Free-running: absolute-time periodic loop at h
// (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC), mission time from TimeSync frames.
// On exit prints one summary line with every drop counter to stderr.
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "firmware/app/app_driver.hpp"
#include "firmware/app/lockstep_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "hal/bus_contract.hpp"
#include "hal/linux/bus_spec.hpp"
#include "hal/linux/linux_clock.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/can_sil/candump_log.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

std::uint64_t mono_now() {
  return auv::hal::MonotonicClock{}.now_us();
}

struct Options {
  std::string scenario;
  int vehicle = 0;
  std::string bus = "socketcan:vcan0";
  bool classic = false;
  bool lockstep = false;
  bool mlock = false;
  int fifo = 0;
  double duration = -1;
  std::string scheme;
  long long seed = -1;
  std::string replay;
  std::string out_log;
  double idle_exit = 30.0;
  bool quiet = false;
};

void print_summary(const auv::VehicleApp& app, int vehicle) {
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
               "traj_rx=%u deadline_misses=%u tx_timeouts=%u tx_errors=%u control_us(min/mean/"
               "max)=%u/%u/%u dropped:%s\n",
               vehicle, auv::mode_name(app.mode()), c.steps, c.fallback_steps, c.safe_steps,
               c.nav_rx, c.traj_rx, c.deadline_misses, c.tx_timeouts, c.tx_errors,
               app.control_perf().min_us, app.control_perf().mean_us(), app.control_perf().max_us,
               drops.c_str());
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
  static_cast<auv::sim::CandumpWriter*>(log)->write(f, t);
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

// The vehicle loop over one HAL backend (a template: the backend is fixed per instantiation).
template <class Bus>
int run(Bus& bus, auv::VehicleApp& app, const Options& o, auv::sim::CandumpWriter* out_log) {
  static_assert(auv::hal::is_can_bus_v<Bus>, "auv_fw runs on a HAL CAN bus");
  using auv::time_us;
  const auto v = static_cast<std::uint8_t>(o.vehicle - 1);
  if (o.lockstep) {
    auv::LockstepDriver<Bus> driver(app, bus);
    if (out_log != nullptr) driver.set_tap(&log_sent, out_log);
    // Announce ourselves (a status frame) until the simulator talks to us.
    auv::can::Encoder hello_enc(o.classic ? auv::can::FrameMode::kClassic
                                          : auv::can::FrameMode::kFd);
    std::uint64_t next_hello = 0;
    bool sim_heard = false;
    std::uint64_t last_rx = mono_now();
    while (!g_stop && !app.end_requested()) {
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
        std::fprintf(stderr, "auv_fw vehicle %d: bus error, exiting\n", o.vehicle);
        print_summary(app, o.vehicle);
        print_bus(bus.stats(), o.vehicle);
        return 1;
      }
      if (r == auv::hal::RecvResult::kTimeout) {
        if (static_cast<double>(mono_now() - last_rx) > o.idle_exit * 1e6) {
          std::fprintf(stderr, "auv_fw vehicle %d: no frames for %.0f s, exiting\n", o.vehicle,
                       o.idle_exit);
          print_summary(app, o.vehicle);
          print_bus(bus.stats(), o.vehicle);
          return 1;
        }
        continue;
      }
      last_rx = mono_now();
      if (f.id == auv::can::can_id(auv::can::MessageKind::kTimeSync, 0) ||
          f.id == auv::can::can_id(auv::can::MessageKind::kLeaderReference, 0)) {
        sim_heard = true;
      }
      driver.on_frame(f, mono_now() + 50000);
    }
  } else {
    // Free-running: absolute-time periodic loop.
    const time_us h = app.config().controller.control_period;
    const std::uint64_t start = mono_now();
    std::int64_t mission_offset = 0;  // mission time = monotonic - start + offset
    std::uint64_t next = start;
    while (!g_stop && !app.end_requested()) {
      next += h;
      // Receive until the next period starts.
      for (;;) {
        auv::can::CanFrame f;
        const std::uint64_t now = mono_now();
        if (now >= next) break;
        if (bus.receive(&f, next) != auv::hal::RecvResult::kFrame) continue;
        const auto mission =
            static_cast<time_us>(static_cast<std::int64_t>(mono_now() - start) + mission_offset);
        app.on_frame(f, mission);
        time_us sync = 0;
        if (app.take_sync(&sync)) {
          mission_offset =
              static_cast<std::int64_t>(sync) - static_cast<std::int64_t>(mono_now() - start);
        }
      }
      timespec ts{static_cast<time_t>(next / 1000000), static_cast<long>((next % 1000000) * 1000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
      }
      const std::uint64_t woke = mono_now();
      if (woke > next + h / 2) app.note_deadline_miss();
      if (woke > next + h) next = woke;  // do not try to catch up a backlog of periods
      const auto t = static_cast<time_us>(static_cast<std::int64_t>(woke - start) + mission_offset);
      app.step(t);
      if (out_log != nullptr) {
        for (std::size_t k = 0; k < app.outbox_size(); ++k) log_sent(out_log, app.outbox()[k], t);
      }
      auv::flush_outbox(app, bus, mono_now() + 50000);
      if (o.duration > 0 && static_cast<double>(woke - start) > o.duration * 1e6) break;
    }
  }
  if (!o.quiet) {
    print_summary(app, o.vehicle);
    print_bus(bus.stats(), o.vehicle);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"auv_fw: AUV formation firmware for Linux (one vehicle)"};
  Options o;
  cli.add_option("-s,--scenario", o.scenario, "Scenario file (the vehicle's parameter upload)")
      ->required();
  cli.add_option("-v,--vehicle", o.vehicle, "Vehicle number, 1-based")->required();
  cli.add_option("-b,--bus", o.bus, "socketcan:IFACE or hub:NAME (userspace bus)")
      ->capture_default_str();
  cli.add_flag("--classic", o.classic, "Send classic CAN frames (8 bytes) instead of CAN FD");
  cli.add_flag("--lockstep", o.lockstep, "Step on the simulator's TimeSync frames");
  cli.add_flag("--mlockall", o.mlock, "Lock all memory (mlockall)");
  cli.add_option("--sched-fifo", o.fifo, "Run with SCHED_FIFO at this priority (1..99)");
  cli.add_option("--duration", o.duration, "Scenario override; free-running: stop after (s)");
  cli.add_option("--scheme", o.scheme, "Scenario override: controller scheme");
  cli.add_option("--seed", o.seed, "Scenario override: seed");
  cli.add_option("--replay", o.replay, "Replay a candump -l log instead of opening a bus");
  cli.add_option("--out-log", o.out_log, "Write every frame this firmware sends (candump -l)");
  cli.add_option("--idle-exit", o.idle_exit, "Lockstep: exit after this long without frames (s)")
      ->capture_default_str();
  cli.add_flag("-q,--quiet", o.quiet, "No summary line");
  CLI11_PARSE(cli, argc, argv);

  auv::sim::Scenario s;
  try {
    s = auv::sim::load_scenario(o.scenario);
    if (!o.scheme.empty()) s.scheme = o.scheme;
    if (o.duration > 0) s.duration = o.duration;
    if (o.seed >= 0) s.seed = static_cast<std::uint64_t>(o.seed);
    auv::sim::validate_scenario(s);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (o.vehicle < 1 || static_cast<std::size_t>(o.vehicle) > s.vehicles.size()) {
    std::cerr << "error: --vehicle must be 1.." << s.vehicles.size() << "\n";
    return 2;
  }
  const auto mode = o.classic ? auv::can::FrameMode::kClassic : auv::can::FrameMode::kFd;
  auto app = std::make_unique<auv::VehicleApp>();  // large: not on the stack
  auv::AppConfig cfg;
  try {
    cfg = auv::sim::app_config(s, static_cast<std::size_t>(o.vehicle - 1), mode);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  cfg.perf_clock = &mono_now;
  const auv::Status st = app->init(cfg);
  if (st != auv::Status::kOk) {
    std::cerr << "error: vehicle " << o.vehicle
              << ": configuration rejected: " << auv::to_string(st) << "\n";
    return 2;
  }

  auv::sim::CandumpWriter out_log;
  if (!o.out_log.empty() && !out_log.open(o.out_log, "vcan0")) {
    std::cerr << "error: cannot write " << o.out_log << "\n";
    return 2;
  }

  if (!o.replay.empty()) {
    std::vector<auv::sim::LogRecord> records;
    try {
      records = auv::sim::read_candump_file(o.replay);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
    NoBus none;
    auv::LockstepDriver<NoBus> driver(*app, none);
    driver.set_tap(&log_sent, &out_log);
    for (const auv::sim::LogRecord& r : records) driver.on_frame(r.frame, 0);
    if (!o.quiet) print_summary(*app, o.vehicle);
    return 0;
  }

  auv::hal::StderrLog log{"auv_fw"};
  if (o.mlock && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    auv::hal::log_printf(log, auv::hal::LogLevel::kWarning, "mlockall: %s", strerror(errno));
  }
  if (o.fifo > 0) {
    sched_param sp{};
    sp.sched_priority = o.fifo;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      auv::hal::log_printf(log, auv::hal::LogLevel::kWarning, "SCHED_FIFO %d: %s", o.fifo,
                           strerror(errno));
    }
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);

  auv::hal::BusSpec spec;
  std::string bus_error;
  if (!auv::hal::parse_bus_spec(o.bus, &spec, &bus_error)) {
    std::cerr << "error: --bus: " << bus_error << "\n";
    return 2;
  }
  int rc = 0;
  if (!auv::hal::open_bus(spec, true, 5000000, &bus_error, [&](auto& bus) {
        rc = run(bus, *app, o, out_log.is_open() ? &out_log : nullptr);
      })) {
    std::cerr << "error: " << bus_error << "\n";
    return 3;
  }
  return rc;
}
