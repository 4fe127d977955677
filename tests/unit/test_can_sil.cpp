// SIL over CAN: candump logs, lockstep equivalence of the CAN SIL with the in-process
// run_sil(), mode transitions on missing navigation, neighbour links on silence, log replay.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "hal/clock.hpp"
#include "hal/linux/candump_log.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
using auv::hal::format_candump;
using auv::hal::LogRecord;
using auv::hal::parse_candump;
using auv::hal::read_candump_file;

namespace {

Scenario paper(double duration) {
  Scenario s = load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  s.duration = duration;
  validate_scenario(s);
  return s;
}

// Bit-for-bit comparison of two runs, sample by sample.
void require_identical(const RunLog& a, const RunLog& b) {
  REQUIRE(a.t.size() == b.t.size());
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    REQUIRE(a.t[k] == b.t[k]);
    for (std::size_t i = 0; i < a.steps[k].size(); ++i) {
      INFO("step " << k << " vehicle " << i + 1);
      const VehicleSample& x = a.steps[k][i];
      const VehicleSample& y = b.steps[k][i];
      REQUIRE(x.eta == y.eta);
      REQUIRE(x.nu == y.nu);
      REQUIRE(x.tau_applied == y.tau_applied);
    }
  }
}

}  // namespace

TEST_CASE("candump -l lines: write/parse round trip, classic, FD and extended ids") {
  Rng rng(5);
  for (int n = 0; n < 2000; ++n) {
    LogRecord r;
    r.stamp_us = rng.next() % 4000000000000000ull;
    r.iface = n % 2 ? "vcan0" : "can1";
    r.frame.fd = n % 3 != 0;
    r.frame.brs = r.frame.fd && (n % 5 == 0);
    r.frame.extended = n % 7 == 0;
    r.frame.id = static_cast<std::uint32_t>(rng.next() & (r.frame.extended ? 0x1FFFFFFF : 0x7FF));
    static const std::uint8_t fd_lens[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
    r.frame.len = r.frame.fd ? fd_lens[rng.next() % 10] : static_cast<std::uint8_t>(rng.next() % 9);
    for (std::size_t k = 0; k < r.frame.len; ++k)
      r.frame.data[k] = static_cast<std::uint8_t>(rng.next());
    const std::string line = format_candump(r);
    LogRecord back;
    std::string err;
    REQUIRE(parse_candump(line, &back, &err));
    REQUIRE(back.stamp_us == r.stamp_us);
    REQUIRE(back.iface == r.iface);
    REQUIRE(back.frame.id == r.frame.id);
    REQUIRE(back.frame.extended == r.frame.extended);
    REQUIRE(back.frame.fd == r.frame.fd);
    REQUIRE(back.frame.brs == r.frame.brs);
    REQUIRE(back.frame.len == r.frame.len);
    REQUIRE(std::equal(r.frame.data.begin(), r.frame.data.begin() + r.frame.len,
                       back.frame.data.begin()));
    REQUIRE(format_candump(back) == line);
  }
  // The exact spelling candump -l uses.
  LogRecord r;
  std::string err;
  REQUIRE(parse_candump("(1609779922.655421) vcan0 343#B204", &r, &err));
  REQUIRE(r.stamp_us == 1609779922655421ull);
  REQUIRE(r.frame.id == 0x343);
  REQUIRE(r.frame.len == 2);
  REQUIRE(r.frame.data[0] == 0xB2);
  REQUIRE(parse_candump("(1609779922.655421) vcan0 120##1" + std::string(24, 'A'), &r, &err));
  REQUIRE(r.frame.fd);
  REQUIRE(r.frame.brs);
  REQUIRE(r.frame.len == 12);
  for (const char* bad :
       {"", "1609779922.655421 vcan0 343#B204", "(1609779922.655421) vcan0 343B204",
        "(1609779922.655421) vcan0 3433#B204", "(1609779922.655421) vcan0 343#B20",
        "(1609779922.655421) vcan0 343#B204B204B204B204B2", "(1609779922.655421) vcan0 343#R",
        "(1609779922.655421) vcan0 343##1"
        "AABBCCDDEEFF001122",  // 9 bytes: not an FD length
        "(x.655421) vcan0 343#B204", "(1609779922.655421) vcan0 G43#B204"}) {
    INFO(bad);
    REQUIRE_FALSE(parse_candump(bad, &r, &err));
    REQUIRE_FALSE(err.empty());
  }
}

TEST_CASE("lockstep CAN SIL equals the in-process SIL bit for bit (20 s, FD and classic)") {
  // Every value crosses the bus as IEEE binary64 and the event order is the same, so there is
  // nothing to tolerate: any difference is a bug in the framing, the app or the ordering.
  Scenario s = paper(20.0);
  const RunLog reference = run_sil(s);
  for (can::FrameMode mode : {can::FrameMode::kFd, can::FrameMode::kClassic}) {
    CanSilOptions opt;
    opt.frame_mode = mode;
    const CanSilResult r = run_can_sil_inprocess(s, opt);
    require_identical(reference, r.log);
    // The whole record, the vehicles' step diagnostics included: the same run.csv.
    const auto a = auv::test::scratch_file("can_sil_eq_sil.csv");
    const auto b = auv::test::scratch_file("can_sil_eq_can.csv");
    REQUIRE(write_run_csv(a.string(), reference));
    REQUIRE(write_run_csv(b.string(), r.log));
    REQUIRE(auv::test::slurp(a) == auv::test::slurp(b));
    std::filesystem::remove(a);
    std::filesystem::remove(b);
    REQUIRE(r.sim_drops.total() == 0);
    for (const auto& row : r.status) {
      for (const ControllerStatusMsg& st : row) {
        REQUIRE(st.mode == VehicleMode::kRun);
        REQUIRE(st.frames_dropped == 0);
      }
    }
  }
}

TEST_CASE("lockstep CAN SIL equals the in-process SIL with navigation noise (same noise stream)") {
  Scenario s = paper(5.0);
  for (int a = 0; a < 5; ++a) {
    s.eta_noise[a] = 0.01;
    s.nu_noise[a] = 0.005;
  }
  require_identical(run_sil(s), run_can_sil_inprocess(s, CanSilOptions{}).log);
}

TEST_CASE("mode: navigation missing for longer than nav_timeout -> safe (zero force), then run") {
  Scenario s = paper(8.0);
  CanSilOptions opt;
  // Vehicle 2's navigation is withheld for t in [5.0, 6.0).
  opt.drop_nav = [](std::size_t i, double t) {
    return i == 1 && t >= 5.0 - 1e-9 && t < 6.0 - 1e-9;
  };
  const CanSilResult r = run_can_sil_inprocess(s, opt);
  const AppConfig cfg = app_config(s, 1, opt.frame_mode);
  REQUIRE(cfg.nav_timeout == 100000);
  REQUIRE(cfg.recovery_hold == 500000);
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    const double t = r.log.t[k];
    const VehicleMode m = r.status[k][1].mode;
    INFO("t = " << t);
    // Last sample at 4.98 s: still fresh at 5.0 (<= 4.98 + 0.1), stale from 5.1 s on.
    // Samples are back at 6.0 s; run again after the 0.5 s recovery hold, at 6.5 s.
    if (t < 5.05 || t > 6.45) {
      REQUIRE(m == VehicleMode::kRun);
    } else {
      REQUIRE(m == VehicleMode::kSafe);
      REQUIRE(r.log.steps[k][1].tau_cmd.isZero(0.0));
    }
    REQUIRE(r.status[k][0].mode == VehicleMode::kRun);  // the others are unaffected
  }
}

TEST_CASE(
    "a silent neighbour: extrapolated while late, dropped from the cost after "
    "neighbour_timeout (mode stays run, status reports it), back in when it resumes") {
  Scenario s = paper(10.0);
  // Find a vehicle that listens to vehicle 1 (index 0).
  std::size_t listener = s.vehicles.size();
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    if (s.adjacency[i][0] > 0) listener = i;
  }
  REQUIRE(listener < s.vehicles.size());
  InProcessHooks hooks;
  // Vehicle 1's trajectory frames are lost for steps in [5.0, 8.0).
  hooks.drop_frame = [](std::size_t i, const can::CanFrame& f, double t) {
    can::MessageKind k{};
    std::uint8_t v = 0;
    return i == 0 && can::classify_id(f.id, &k, &v) && k == can::MessageKind::kTrajectory &&
           t >= 5.0 - 1e-9 && t < 8.0 - 1e-9;
  };
  std::vector<VehicleApp> apps;
  hooks.apps_out = &apps;
  const CanSilResult r = run_can_sil_inprocess(s, CanSilOptions{}, hooks);
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    const double t = r.log.t[k];
    INFO("t = " << t);
    const ControllerStatusMsg& st = r.status[k][listener];
    // A neighbour is not a mode: the listener runs its scheme throughout.
    REQUIRE(st.mode == VehicleMode::kRun);
    REQUIRE_FALSE(r.log.steps[k][listener].tau_cmd.isZero(0.0));
    // Last plan received at 4.9 s (the lockstep receive clock): dropped once the receive age
    // exceeds neighbour_timeout = 0.5 s, i.e. from 5.5 s; the plan sent at 8.0 s is received
    // then and brings vehicle 1 back at the step of 8.1 s.
    const bool lost = t > 5.4 + 1e-9 && t < 8.05;
    REQUIRE(st.neighbours_lost == (lost ? 1u : 0u));
  }
  const AppCounters& c = apps[listener].counters();
  REQUIRE(c.neighbour_drops == 1);
  REQUIRE(c.neighbour_rejoins == 1);
  REQUIRE(c.fallback_steps == 0);
  // The others never lost anyone.
  for (std::size_t i = 0; i < apps.size(); ++i) {
    if (s.adjacency[i][0] > 0) continue;
    REQUIRE(apps[i].counters().neighbour_drops == 0);
  }
}

TEST_CASE("a recorded candump log replays into a firmware app and reproduces its commands") {
  Scenario s = paper(3.0);
  const std::string path = "test_can_sil_replay.log";
  CanSilOptions opt;
  opt.log_path = path;
  const CanSilResult r = run_can_sil_inprocess(s, opt);
  const std::vector<LogRecord> records = read_candump_file(path);
  REQUIRE(records.size() == r.frames_sent + r.frames_received);

  // Replay every frame of the log into a fresh app of vehicle 2, in order, lockstep.
  const std::uint8_t v = 1;
  VehicleApp app;
  REQUIRE(app.init(app_config(s, v, can::FrameMode::kFd)) == Status::kOk);
  hal::LockstepClock clock;
  can::Decoder replay_out, logged;
  logged.listen_none();
  logged.listen(can::MessageKind::kForceCommand, 1u << v);
  replay_out.listen_none();
  replay_out.listen(can::MessageKind::kForceCommand, 1u << v);
  std::vector<ForceCommand> produced, recorded;
  can::Decoded m;
  for (const LogRecord& rec : records) {
    if (logged.accept(rec.frame, rec.stamp_us, &m)) recorded.push_back(m.force);
    {
      test::NoHeapScope guard;  // the firmware's receive + step path is heap-free
      app.on_frame(rec.frame, clock.now_us());
    }
    time_us t = 0;
    if (app.take_step_request(&t)) {
      clock.advance_to(t);
      {
        test::NoHeapScope guard;
        app.step(t);
      }
      for (std::size_t k = 0; k < app.outbox_size(); ++k) {
        if (replay_out.accept(app.outbox()[k], t, &m)) produced.push_back(m.force);
      }
      app.clear_outbox();
    }
  }
  REQUIRE(recorded.size() == r.log.t.size());
  REQUIRE(produced.size() == recorded.size());
  for (std::size_t k = 0; k < produced.size(); ++k) {
    REQUIRE(produced[k].stamp == recorded[k].stamp);
    REQUIRE(produced[k].tau == recorded[k].tau);
  }
  std::remove(path.c_str());
}
