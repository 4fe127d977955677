// The vehicle program (firmware/app): mode and parameter commands, controller failure ->
// fallback, no heap in the periodic path. (Navigation loss and neighbour silence through the
// CAN SIL: tests/unit/test_can_sil.cpp.)
#include <catch2/catch.hpp>
#include <cstring>
#include <limits>
#include <vector>

#include "firmware/app/app_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;

namespace {

sim::Scenario paper() {
  return sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
}

// A tiny bench around one app: the test plays navigation and the simulator's TimeSync.
struct Bench {
  VehicleApp app;
  can::Encoder enc;
  can::Decoder out;
  std::vector<can::Decoded> sent;
  std::uint8_t vehicle = 1;
  time_us t = 1000000;
  explicit Bench(const AppConfig& c) : vehicle(c.controller.vehicle_index) {
    REQUIRE(app.init(c) == Status::kOk);
    out.listen_none();
    out.listen(can::MessageKind::kForceCommand, 0xFFFF);
    out.listen(can::MessageKind::kControllerStatus, 0xFFFF);
  }
  void feed(std::size_t n, const can::CanFrame* f) {
    test::NoHeapScope guard;
    for (std::size_t k = 0; k < n; ++k) app.on_frame(f[k], t);
  }
  template <class... Args>
  void send(const Args&... m) {
    can::CanFrame f[can::kMaxFramesPerTransfer];
    const std::size_t n = enc.encode(m..., f, can::kMaxFramesPerTransfer);
    REQUIRE(n > 0);
    feed(n, f);
  }
  void nav(time_us stamp) {
    NavSolution s;
    s.stamp = stamp;
    // The pose moves with the velocity it reports (a pose standing still at 0.5 m/s
    // would be refused as a frozen sensor).
    s.eta << R(30) + R(0.5) * seconds(s.stamp), R(5), R(-6), R(0), R(1.5);
    s.nu << R(0.5), R(0), R(0), R(0), R(0.01);
    send(vehicle, s);
  }
  // One control period: the 5 navigation samples up to and including t (unless withheld),
  // then the step at t, as the simulator orders them.
  ControllerStatusMsg period(bool with_nav = true) {
    for (int k = 0; k < 5; ++k) {
      if (with_nav) nav(t - static_cast<time_us>(4 - k) * 20000);
    }
    TimeSync ts;
    ts.time = t;
    ts.flags = kTimeSyncStep;
    send(ts);
    time_us step_t = 0;
    REQUIRE(app.take_step_request(&step_t));
    REQUIRE(step_t == t);
    {
      test::NoHeapScope guard;
      app.step(step_t);
    }
    ControllerStatusMsg st;
    bool have_status = false;
    for (std::size_t k = 0; k < app.outbox_size(); ++k) {
      can::Decoded m;
      if (out.accept(app.outbox()[k], t, &m)) {
        sent.push_back(m);
        if (m.type == can::DecodedType::kStatus) {
          st = m.status;
          have_status = true;
        }
      }
    }
    app.clear_outbox();
    REQUIRE(have_status);
    t += 100000;
    return st;
  }
  Vec5 last_force() const {
    for (auto it = sent.rbegin(); it != sent.rend(); ++it) {
      if (it->type == can::DecodedType::kForce) return it->force.tau;
    }
    return Vec5::Constant(R(-1));
  }
};

}  // namespace

TEST_CASE("app: autostart runs, safe and idle commands give zero force, run resumes") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  REQUIRE_FALSE(b.last_force().isZero(0.0));
  ModeCommand safe;
  safe.mode = VehicleMode::kSafe;
  b.send(b.vehicle, safe);
  REQUIRE(b.period().mode == VehicleMode::kSafe);
  REQUIRE(b.last_force().isZero(0.0));
  ModeCommand idle;
  idle.mode = VehicleMode::kIdle;
  b.send(b.vehicle, idle);
  REQUIRE(b.period().mode == VehicleMode::kIdle);
  REQUIRE(b.last_force().isZero(0.0));
  ModeCommand fallback;  // cannot be commanded: ignored
  fallback.mode = VehicleMode::kFallback;
  b.send(b.vehicle, fallback);
  REQUIRE(b.period().mode == VehicleMode::kIdle);
  ModeCommand run;
  run.mode = VehicleMode::kRun;
  b.send(b.vehicle, run);
  // From idle (not a degraded mode) straight to run.
  REQUIRE(b.period().mode == VehicleMode::kRun);
  REQUIRE_FALSE(b.last_force().isZero(0.0));
  // A command for another vehicle is not ours.
  b.send(static_cast<std::uint8_t>(b.vehicle + 1), safe);
  REQUIRE(b.period().mode == VehicleMode::kRun);
}

TEST_CASE("app: without autostart the vehicle idles until commanded") {
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.autostart = false;
  Bench b(c);
  REQUIRE(b.period().mode == VehicleMode::kIdle);
  REQUIRE(b.last_force().isZero(0.0));
}

TEST_CASE("app: parameter command changes the navigation timeout") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  ParameterCommand p;
  p.id = ParameterId::kNavTimeout;
  p.value = 0.5;  // s
  b.send(b.vehicle, p);
  REQUIRE(b.app.config().nav_timeout == 500000);
  // The last sample is stamped at the last step; with 0.5 s the vehicle keeps running for 5
  // periods without navigation (t - last <= 0.5 s) and goes safe at the 6th (0.6 s > 0.5 s).
  for (int k = 0; k < 5; ++k) REQUIRE(b.period(false).mode == VehicleMode::kRun);
  REQUIRE(b.period(false).mode == VehicleMode::kSafe);
  // Out of range (negative, or beyond 60 s): refused, the value stays.
  p.value = -1;
  b.send(b.vehicle, p);
  p.value = 1e6;
  b.send(b.vehicle, p);
  REQUIRE(b.app.config().nav_timeout == 500000);
}

// A configuration whose MPC cannot solve (NaN tracking weight: the solver reports a numerical
// failure on every step) while the backstepping laws, which do not read the weights, work.
AppConfig failing_mpc(sim::Scenario s, const char* scheme) {
  s.scheme = scheme;
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.controller.weights.q1[0] = std::numeric_limits<real_t>::quiet_NaN();
  return c;
}

TEST_CASE("app: a failing MPC step -> the controller's fallback laws, reported and counted") {
  // The fallback is the bounded backstepping law on the fallback observer (the configured
  // FFTESO): exactly what a backstepping-only app commands from the same inputs, for scheme
  // (a) (whose observer is the fallback's) and scheme (b) (whose LESO is not).
  const sim::Scenario s = paper();
  for (const char* scheme : {"hierarchical_dlmpc", "conventional_dlmpc"}) {
    INFO(scheme);
    AppConfig bs = sim::app_config(s, 1, can::FrameMode::kFd);
    REQUIRE(bs.controller.scheme == Scheme::kBackstepping);
    Bench a(failing_mpc(s, scheme)), ref(bs);
    for (int k = 0; k < 3; ++k) {
      const ControllerStatusMsg st = a.period();
      REQUIRE(ref.period().mode == VehicleMode::kRun);
      REQUIRE(st.mode == VehicleMode::kFallback);
      REQUIRE(st.solver_status == static_cast<std::uint8_t>(SolverStatus::kNumericalFailure));
      REQUIRE(a.app.last_output().diag.mpc_fallback);
      REQUIRE(a.app.counters().fallback_steps == static_cast<std::uint32_t>(k + 1));
      REQUIRE(a.app.counters().solver_fallbacks == static_cast<std::uint32_t>(k + 1));
      REQUIRE_FALSE(a.last_force().isZero(0.0));
      REQUIRE(a.last_force() == ref.last_force());
    }
  }
}

TEST_CASE("app: one controller, one fallback path: sizeof(VehicleApp) has no second controller") {
  // What the app is made of: its controller, codec, outbox, neighbour plans, mission receiver
  // and scalars.
  constexpr std::size_t parts = sizeof(FormationController) + sizeof(MissionReceiver) +
                                sizeof(can::Decoder) + sizeof(can::Encoder) + sizeof(can::Decoded) +
                                VehicleApp::kOutboxFrames * sizeof(can::CanFrame) +
                                2 * kMaxNeighbours * sizeof(TrajectoryBroadcast) +
                                sizeof(ControlOutput) + sizeof(AppConfig) + 1024;
  static_assert(sizeof(VehicleApp) <= parts, "VehicleApp holds more than one controller");
  WARN("sizeof(VehicleApp) = " << sizeof(VehicleApp) << " B, sizeof(FormationController) = "
                               << sizeof(FormationController) << " B, sizeof(can::Decoder) = "
                               << sizeof(can::Decoder) << " B (" << sizeof(real_t) * 8
                               << "-bit real_t, scheme mask " << kCompiledSchemeMask << ")");
  CHECK(sizeof(VehicleApp) <= parts);
  CHECK(sizeof(VehicleApp) < 2 * sizeof(FormationController) + sizeof(can::Decoder));
}

TEST_CASE("app: a navigation sample stamped in the future is refused, not latched") {
  // On its own the wild stamp would make every genuine sample "stale" and keep the vehicle
  // running on one frozen sample: it must be dropped (counted), genuine samples keep coming,
  // and the navigation timeout still fires when they stop.
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  b.nav(b.t + 10000000);  // 10 s ahead of the receive time
  REQUIRE(b.app.decoder().drops()[can::DropReason::kFuture] == 1);
  const std::uint32_t before = b.app.counters().nav_rx;
  // (No neighbour plans reach this bench: the vehicle tracks the leader alone; only safe
  // means the navigation was judged stale.)
  for (int k = 0; k < 3; ++k) REQUIRE(b.period().mode != VehicleMode::kSafe);
  REQUIRE(b.app.counters().nav_rx == before + 15);
  // A stamp at the lead allowed (one control period) is taken; it keeps the navigation fresh
  // until min(stamp, receive + lead) + nav_timeout = t + 0.2 s, and not a period longer.
  b.nav(b.t + 100000);
  REQUIRE(b.app.counters().nav_rx == before + 16);
  for (int k = 0; k < 3; ++k) REQUIRE(b.period(false).mode != VehicleMode::kSafe);
  REQUIRE(b.period(false).mode == VehicleMode::kSafe);
  REQUIRE(b.last_force().isZero(0.0));
}

TEST_CASE("app: a TimeSync from the future is refused, only the time master ends the run") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  TimeSync wild;
  wild.time = b.t + 3600000000ull;  // an hour ahead
  wild.flags = kTimeSyncStep;
  b.send(wild);
  time_us t = 0;
  REQUIRE_FALSE(b.app.take_step_request(&t));
  REQUIRE(b.app.decoder().drops()[can::DropReason::kFuture] == 1);
  // The genuine clock goes on: every period still steps (period() requires the request).
  for (int k = 0; k < 3; ++k) REQUIRE(b.period().mode == VehicleMode::kRun);

  // An end flag from a vehicle (node 1 + v) is not the mission computer's: ignored, counted.
  TimeSync end;
  end.time = b.t;
  end.flags = kTimeSyncEnd;
  end.source = node_of_vehicle(2);
  b.send(end);
  REQUIRE_FALSE(b.app.end_requested());
  REQUIRE(b.app.decoder().drops()[can::DropReason::kSource] == 1);
  REQUIRE(b.period().mode == VehicleMode::kRun);
  end.source = kNodeMission;
  end.time = b.t;
  b.send(end);
  REQUIRE(b.app.end_requested());

  // A vehicle configured with another time master follows that node only.
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.time_master = node_of_vehicle(0);
  Bench m(c);
  TimeSync sync;
  sync.time = m.t;
  sync.flags = kTimeSyncStep;
  m.send(sync);  // from the mission computer: not this fleet's master
  REQUIRE_FALSE(m.app.take_step_request(&t));
  sync.source = node_of_vehicle(0);
  m.send(sync);
  REQUIRE(m.app.take_step_request(&t));
  REQUIRE(t == m.t);
}

TEST_CASE("app: a leader reference the laws cannot use is refused, the last good one stays") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  Bench ref(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  REQUIRE(ref.period().mode == VehicleMode::kRun);
  const HelixParams good = b.app.config().controller.reference.helix;
  for (int bad = 0; bad < 2; ++bad) {
    LeaderReference lr;
    lr.helix = good;
    if (bad == 0) lr.helix.angular_rate = R(0);  // a |w| = 0: 0/0 in the tangent angles
    if (bad == 1) lr.helix.radius = R(0);
    b.send(lr);
    REQUIRE(b.app.counters().references_rejected == static_cast<std::uint32_t>(bad + 1));
    REQUIRE(std::memcmp(&b.app.config().controller.reference.helix, &good, sizeof(HelixParams)) ==
            0);
    REQUIRE(b.period().mode == VehicleMode::kRun);
    REQUIRE(ref.period().mode == VehicleMode::kRun);
    REQUIRE(all_finite(b.last_force()));
    REQUIRE(b.last_force() == ref.last_force());  // the controller was not touched
  }
  REQUIRE(b.app.counters().nonfinite_commands == 0);
}

TEST_CASE("app: a non-finite command is never sent: zero force, safe, counted") {
  // Gains at the largest finite value pass validation but overflow the laws (inf - inf).
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.controller.gains.kp = Vec5::Constant(std::numeric_limits<real_t>::max());
  c.controller.gains.kv = Vec5::Constant(std::numeric_limits<real_t>::max());
  Bench b(c);
  const ControllerStatusMsg st = b.period();
  REQUIRE(st.mode == VehicleMode::kSafe);
  REQUIRE(b.app.counters().nonfinite_commands == 1);
  // A force command went out, and it is zero.
  REQUIRE(b.last_force().isZero(0.0));
  REQUIRE(b.app.counters().encode_failures == 0);
}

TEST_CASE("app: a navigation sample the controller refuses (singular pitch) is counted") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  NavSolution n;
  n.stamp = b.t;
  n.eta << R(30), R(5), R(-6), R(1.55), R(1.5);  // |theta| >= 1.5 rad: J not usable
  n.nu = Vec5::Zero();
  b.send(b.vehicle, n);
  REQUIRE(b.app.counters().nav_rejected == 1);
}

TEST_CASE("app: init() after a run behaves exactly as a new app") {
  // Every member is reset: the same inputs give the same frames, byte for byte.
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  Bench used(c);
  for (int k = 0; k < 4; ++k) used.period();
  used.period(false);
  c.autostart = false;  // the first steps are idle: their status reports the state after init
  REQUIRE(used.app.init(c) == Status::kOk);
  Bench fresh(c);
  used.t = fresh.t = 5000000;
  for (int k = 0; k < 4; ++k) {
    if (k == 2) {
      ModeCommand run;
      run.mode = VehicleMode::kRun;
      used.send(used.vehicle, run);
      fresh.send(fresh.vehicle, run);
    }
    used.period();
    fresh.period();
    REQUIRE(used.app.outbox_size() == 0);
  }
  REQUIRE(used.sent.size() > fresh.sent.size());
  const std::size_t offset = used.sent.size() - fresh.sent.size();
  for (std::size_t k = 0; k < fresh.sent.size(); ++k) {
    INFO("message " << k);
    const can::Decoded& u = used.sent[offset + k];
    const can::Decoded& f = fresh.sent[k];
    REQUIRE(u.type == f.type);
    if (f.type == can::DecodedType::kForce) REQUIRE(u.force.tau == f.force.tau);
    if (f.type == can::DecodedType::kStatus) {
      REQUIRE(u.status.mode == f.status.mode);
      REQUIRE(u.status.ctrl_status == f.status.ctrl_status);
      REQUIRE(u.status.nav_rx == f.status.nav_rx);
      REQUIRE(u.status.frames_dropped == f.status.frames_dropped);
    }
  }
  REQUIRE(std::memcmp(&used.app.counters(), &fresh.app.counters(), sizeof(AppCounters)) == 0);
}

TEST_CASE("app: a failed init leaves the app not ready") {
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  Bench b(c);
  REQUIRE(b.period().mode == VehicleMode::kRun);
  c.controller.control_period = 0;  // refused by validate()
  REQUIRE(b.app.init(c) != Status::kOk);
  b.app.step(b.t);
  REQUIRE(b.app.outbox_size() == 0);
}

TEST_CASE(
    "app: acceptance filters pass exactly the vehicle's ids (sync, its commands and nav, "
    "trajectories)") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kClassic));  // vehicle 2 (index 1)
  hal::CanFilter f[kAcceptanceFilters];
  acceptance_filters(b.app, f);
  std::size_t passed = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    const bool expected = id == 0x010 || id == 0x014 || id == 0x018 || id == 0x01C || id == 0x021 ||
                          id == 0x031 || id == 0x101 || id == 0x111 || (id & 0x7F0) == 0x200;
    INFO("id 0x" << std::hex << id);
    REQUIRE(hal::passes(f, kAcceptanceFilters, id) == expected);
    passed += expected ? 1 : 0;
  }
  REQUIRE(passed == 8 + 16);
  // Everything the decoder listens to passes: the neighbours' trajectories among them.
  for (std::uint8_t k = 0; k < b.app.config().controller.neighbours.count; ++k) {
    const std::uint8_t n = b.app.config().controller.neighbours.index[k];
    REQUIRE(hal::passes(f, kAcceptanceFilters, can::can_id(can::MessageKind::kTrajectory, n)));
  }
}

TEST_CASE(
    "app: a frozen navigation sensor (pose standing still at a non-zero velocity) is "
    "refused and times out to safe, and the vehicle recovers when it moves again") {
  const sim::Scenario s = paper();
  Bench b(sim::app_config(s, 1, can::FrameMode::kFd));
  REQUIRE(b.period().mode == VehicleMode::kRun);
  NavSolution frozen;
  frozen.stamp = b.t - 100000;
  frozen.eta << R(30) + R(0.5) * seconds(frozen.stamp), R(5), R(-6), R(0), R(1.5);
  frozen.nu << R(0.5), R(0), R(0), R(0), R(0.01);
  // The same pose with advancing stamps for 3 periods (15 samples): every repeat refused.
  VehicleMode m = VehicleMode::kRun;
  for (int p = 0; p < 3; ++p) {
    for (int k = 0; k < 5; ++k) {
      frozen.stamp = b.t - static_cast<time_us>(4 - k) * 20000;
      b.send(b.vehicle, frozen);
    }
    m = b.period(false).mode;
  }
  REQUIRE(b.app.counters().nav_frozen == 15);
  REQUIRE(m == VehicleMode::kSafe);
  REQUIRE(b.last_force().isZero(0.0));
  // Moving samples again: run after recovery_hold.
  for (int k = 0; k < 8; ++k) m = b.period().mode;
  REQUIRE(m == VehicleMode::kRun);
  REQUIRE(b.app.counters().nav_frozen == 15);
}
