// Neighbour links judged by receive time (firmware/formation/neighbour_liveness.hpp) and what
// the vehicle program does with them: extrapolate a late neighbour, drop a silent one from the
// cost (leader-only tracking when none is left, reported in the status), take it back when its
// broadcasts resume. (The same through the CAN SIL: tests/unit/test_can_sil.cpp.)
#include <catch2/catch.hpp>
#include <vector>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/formation/neighbour_liveness.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;

TEST_CASE("liveness: silent -> fresh -> late -> dropped by receive age, rejoin on a new frame") {
  NeighbourLiveness l;
  l.reset(2, 150000, 500000);
  REQUIRE(l.count() == 2);
  REQUIRE(l.update(0).dropped == 0);
  REQUIRE(l.link(0) == NeighbourLink::kSilent);
  REQUIRE(l.leader_only());  // neighbours configured, none heard: nothing to track but the leader
  l.heard(0, 1000000);
  l.heard(1, 1000000);
  REQUIRE(l.update(1100000).dropped == 0);
  REQUIRE(l.link(0) == NeighbourLink::kFresh);
  REQUIRE(l.in_cost() == 2);
  REQUIRE_FALSE(l.leader_only());
  // Age 150 ms is still fresh, 150 ms + 1 us late; both stay in the cost.
  l.update(1150000);
  REQUIRE(l.link(0) == NeighbourLink::kFresh);
  l.update(1150001);
  REQUIRE(l.link(0) == NeighbourLink::kLate);
  REQUIRE(l.in_cost() == 2);
  // Slot 1 keeps talking, slot 0 goes silent: dropped once its age exceeds 500 ms, once.
  l.heard(1, 1500000);
  REQUIRE(l.update(1500000).dropped == 0);
  const NeighbourLiveness::Changes c = l.update(1500001);
  REQUIRE(c.dropped == 1u);
  REQUIRE(l.link(0) == NeighbourLink::kDropped);
  REQUIRE(l.update(1600000).dropped == 0);  // reported once
  REQUIRE(l.mask(NeighbourLink::kDropped) == 1u);
  REQUIRE(l.in_cost() == 1);
  // Slot 1 silent too: leader only.
  l.update(2000001);
  REQUIRE(l.mask(NeighbourLink::kDropped) == 3u);
  REQUIRE(l.leader_only());
  REQUIRE(l.drops() == 2);
  // A new frame of slot 0: back in at the next update, counted as a rejoin.
  l.heard(0, 2100000);
  const NeighbourLiveness::Changes r = l.update(2100000);
  REQUIRE(r.rejoined == 1u);
  REQUIRE(l.link(0) == NeighbourLink::kFresh);
  REQUIRE_FALSE(l.leader_only());
  REQUIRE(l.rejoins() == 1);
}

TEST_CASE("liveness: a stale or out-of-order receive time never rejuvenates, bad slots ignored") {
  NeighbourLiveness l;
  l.reset(1, 150000, 500000);
  l.heard(0, 1000000);
  l.heard(0, 400000);  // an older receive time (e.g. a reordered delivery) keeps the newer one
  l.update(1500001);
  REQUIRE(l.link(0) == NeighbourLink::kDropped);
  l.heard(5, 1500001);  // not a slot
  REQUIRE(l.link(5) == NeighbourLink::kSilent);
  l.update(1500002);
  REQUIRE(l.link(0) == NeighbourLink::kDropped);
  // A shorter timeout takes effect at the next update.
  l.heard(0, 2000000);
  l.update(2000000);
  l.set_drop_after(100000);
  l.update(2100001);
  REQUIRE(l.link(0) == NeighbourLink::kDropped);
}

namespace {

sim::Scenario paper() {
  return sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
}

// One app, the test plays navigation, a neighbour's broadcasts (with a sender stamp of the
// test's choosing) and the simulator's TimeSync.
struct LinkBench {
  VehicleApp app;
  can::Encoder enc;
  can::Decoder out;
  std::uint8_t vehicle;
  std::uint8_t neighbour;
  time_us t = 1000000;
  explicit LinkBench(const AppConfig& c)
      : vehicle(c.controller.vehicle_index), neighbour(c.controller.neighbours.index[0]) {
    REQUIRE(c.controller.neighbours.count >= 1);
    REQUIRE(app.init(c) == Status::kOk);
    out.listen_none();
    out.listen(can::MessageKind::kControllerStatus, 0xFFFF);
  }
  template <class... Args>
  void send(const Args&... m) {
    can::CanFrame f[can::kMaxFramesPerTransfer];
    const std::size_t n = enc.encode(m..., f, can::kMaxFramesPerTransfer);
    REQUIRE(n > 0);
    test::NoHeapScope guard;
    for (std::size_t k = 0; k < n; ++k) app.on_frame(f[k], t);
  }
  // Every neighbour's plan, sent now (received at the bench's clock t) with the given stamp.
  void broadcast(time_us stamp) {
    const NeighbourSet& ns = app.config().controller.neighbours;
    for (std::uint8_t k = 0; k < ns.count; ++k) {
      TrajectoryBroadcast b;
      b.vehicle_index = ns.index[k];
      b.stamp = stamp;
      b.period = 100000;
      b.length = 11;
      for (std::uint8_t n = 0; n < b.length; ++n) {
        b.eta[n] << R(30), R(5) + R(0.05) * n, R(-6), R(0), R(1.5);
      }
      send(b);
    }
  }
  ControllerStatusMsg period() {
    for (int k = 0; k < 5; ++k) {
      NavSolution s;
      s.stamp = t - static_cast<time_us>(4 - k) * 20000;
      // The pose moves with the velocity it reports (a pose standing still at 0.5 m/s
      // would be refused as a frozen sensor).
      s.eta << R(30) + R(0.5) * seconds(s.stamp), R(5), R(-6), R(0), R(1.5);
      s.nu << R(0.5), R(0), R(0), R(0), R(0.01);
      send(vehicle, s);
    }
    TimeSync ts;
    ts.time = t;
    ts.flags = kTimeSyncStep;
    send(ts);
    time_us step_t = 0;
    REQUIRE(app.take_step_request(&step_t));
    {
      test::NoHeapScope guard;
      app.step(step_t);
    }
    ControllerStatusMsg st;
    bool have = false;
    for (std::size_t k = 0; k < app.outbox_size(); ++k) {
      can::Decoded m;
      if (out.accept(app.outbox()[k], t, &m) && m.type == can::DecodedType::kStatus) {
        st = m.status;
        have = true;
      }
    }
    app.clear_outbox();
    REQUIRE(have);
    t += 100000;
    return st;
  }
  std::uint8_t all_neighbours() const {
    return static_cast<std::uint8_t>((1u << app.config().controller.neighbours.count) - 1u);
  }
};

}  // namespace

TEST_CASE(
    "app: a late neighbour stays in the cost, a silent one is dropped (leader-only, "
    "status says so, mode stays run), and rejoins when its broadcasts resume") {
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.neighbour_timeout = 500000;
  LinkBench b(c);
  const std::uint8_t count = c.controller.neighbours.count;
  for (int k = 0; k < 5; ++k) {
    b.broadcast(b.t);  // this step's plan, applied at the next step
    REQUIRE(b.period().neighbours_lost == 0);
  }
  for (std::uint8_t k = 0; k < count; ++k) REQUIRE(b.app.controller().has_neighbour_plan(k));
  // Silent from now on. Last received at t0 = b.t - 100 ms: late from 1.5 periods, still in
  // the cost (extrapolated) up to an age of 500 ms, dropped after.
  const time_us last_rx = b.t - 100000;
  while (b.t <= last_rx + 500000) {
    const ControllerStatusMsg st = b.period();
    REQUIRE(st.mode == VehicleMode::kRun);
    REQUIRE(st.neighbours_lost == 0);
    REQUIRE(b.app.controller().has_neighbour_plan(0));
  }
  REQUIRE(b.app.neighbour_links().link(0) == NeighbourLink::kLate);
  const ControllerStatusMsg lost = b.period();
  REQUIRE(lost.mode == VehicleMode::kRun);
  REQUIRE(lost.neighbours_lost == b.all_neighbours());
  REQUIRE(b.app.neighbour_links().leader_only());
  for (std::uint8_t k = 0; k < count; ++k) REQUIRE_FALSE(b.app.controller().has_neighbour_plan(k));
  REQUIRE(b.app.counters().neighbour_drops == count);
  REQUIRE(b.app.counters().fallback_steps == 0);
  const std::uint32_t leader_only = b.app.counters().leader_only_steps;
  REQUIRE(b.period().mode == VehicleMode::kRun);
  REQUIRE(b.app.counters().leader_only_steps == leader_only + 1);
  // Resumes: back in the cost at the next step, without restart.
  b.broadcast(b.t - 100000);
  REQUIRE(b.period().neighbours_lost == 0);
  REQUIRE(b.app.counters().neighbour_rejoins == count);
  for (std::uint8_t k = 0; k < count; ++k) REQUIRE(b.app.controller().has_neighbour_plan(k));
}

TEST_CASE("app: a neighbour's stamp cannot keep it alive, its receive time does") {
  // A neighbour whose frames stop but whose last plan was stamped in the (allowed) future is
  // judged by when it arrived, not by its stamp.
  const sim::Scenario s = paper();
  AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  c.neighbour_timeout = 500000;
  LinkBench b(c);
  b.broadcast(b.t + 100000);  // a stamp at the allowed lead
  const time_us rx = b.t;
  while (b.t <= rx + 500000) REQUIRE(b.period().neighbours_lost == 0);
  REQUIRE(b.period().neighbours_lost == b.all_neighbours());

  // A neighbour repeating one old plan: the repeats are refused as stale (counted), so the
  // link ages from the first arrival and times out.
  LinkBench o(c);
  const time_us first_rx = o.t;
  const time_us old_stamp = o.t;
  while (o.t <= first_rx + 500000) {
    o.broadcast(old_stamp);
    REQUIRE(o.period().neighbours_lost == 0);
  }
  o.broadcast(old_stamp);
  REQUIRE(o.period().neighbours_lost == o.all_neighbours());
  REQUIRE(o.app.decoder().drops()[can::DropReason::kStale] >= 5u);
}
