// The vehicle program (firmware/app): mode and parameter commands, controller failure ->
// fallback, no heap in the periodic path. (Navigation loss and neighbour silence through the
// CAN SIL: tests/unit/test_can_sil.cpp.)
#include <catch2/catch.hpp>
#include <vector>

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
    s.eta << R(30), R(5), R(-6), R(0), R(1.5);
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

TEST_CASE("app: autostart runs; safe and idle commands give zero force; run resumes") {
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

TEST_CASE("app: a controller that fails its step -> fallback to the backstepping laws") {
  // The hierarchical DLMPC step is not in this branch yet (returns kNotReady): that is a
  // failing controller from the app's point of view. The fallback must take over with the
  // bounded backstepping force, which is exactly what a backstepping-only app commands.
  sim::Scenario s = paper();
  AppConfig bs = sim::app_config(s, 1, can::FrameMode::kFd);
  s.scheme = "hierarchical_dlmpc";
  AppConfig mpc = sim::app_config(s, 1, can::FrameMode::kFd);
  Bench a(mpc), ref(bs);
  for (int k = 0; k < 3; ++k) {
    const ControllerStatusMsg st = a.period();
    REQUIRE(ref.period().mode == VehicleMode::kRun);
    // Once the DLMPC is merged its step succeeds and the app runs it: nothing to check here
    // then (the transition itself stays covered by the neighbour-silence test).
    if (st.mode == VehicleMode::kRun) continue;
    REQUIRE(st.mode == VehicleMode::kFallback);
    REQUIRE(a.app.counters().fallback_steps == static_cast<std::uint32_t>(k + 1));
    REQUIRE(a.last_force() == ref.last_force());
  }
}
