// Missions over CAN into the vehicle program: MissionUpload parts assembled (in any order,
// repeats and strays counted), the mission swapped in at its effective time and acknowledged,
// and every refusal the issue names (too sharp a corner, a speed above the box, a non-finite
// waypoint, a bad CRC) answered with its reason code while the vehicle keeps flying its last
// good mission: its commands bit for bit those of a vehicle that never got the bad upload.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/mission/mission_image.hpp"
#include "firmware/mission/mission_receiver.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/mission_fixture.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;

namespace {

sim::Scenario paper() {
  return sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
}

// The route of tests/support/mission_fixture.hpp starting near the paper fleet.
Mission route_mission(std::uint16_t id, time_us effective) {
  return test::diamond_to_line_mission(id, effective, 30);
}

using Image = test::MissionBytes;
using test::image_of;

// One vehicle's app driven as the lockstep simulator drives it.
struct Bench {
  VehicleApp app;
  can::Encoder enc;
  can::Decoder out;
  std::vector<Vec5> forces;
  std::vector<MissionAck> acks;
  std::uint8_t vehicle = 1;
  time_us t = 1000000;
  explicit Bench(const AppConfig& c) : vehicle(c.controller.vehicle_index) {
    REQUIRE(app.init(c) == Status::kOk);
    out.listen_none();
    out.listen(can::MessageKind::kForceCommand, 0xFFFF);
    out.listen(can::MessageKind::kMissionAck, 0xFFFF);
  }
  template <class... Args>
  void send(const Args&... m) {
    can::CanFrame f[can::kMaxFramesPerTransfer];
    const std::size_t n = enc.encode(m..., f, can::kMaxFramesPerTransfer);
    REQUIRE(n > 0);
    test::NoHeapScope guard;
    for (std::size_t k = 0; k < n; ++k) app.on_frame(f[k], t);
  }
  void upload(const Image& u, std::uint16_t id, std::uint8_t target = kMissionTargetAll) {
    for (std::size_t k = 0; k < mission_part_count(u.size); ++k) send_part(u, id, k, target);
  }
  void send_part(const Image& u, std::uint16_t id, std::size_t k,
                 std::uint8_t target = kMissionTargetAll) {
    MissionUploadPart p;
    REQUIRE(make_mission_part(u.bytes.data(), u.size, id, target, k, &p));
    send(p);
  }
  void period() {
    for (int k = 0; k < 5; ++k) {
      NavSolution s;
      s.stamp = t - static_cast<time_us>(4 - k) * 20000;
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
    collect();
    t += 100000;
  }
  void collect() {
    for (std::size_t k = 0; k < app.outbox_size(); ++k) {
      can::Decoded m;
      if (!out.accept(app.outbox()[k], t, &m)) continue;
      if (m.type == can::DecodedType::kForce) forces.push_back(m.force.tau);
      if (m.type == can::DecodedType::kMissionAck) acks.push_back(m.ack);
    }
    app.clear_outbox();
  }
};

bool same_forces(const std::vector<Vec5>& a, const std::vector<Vec5>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (std::memcmp(a[k].data(), b[k].data(), sizeof(real_t) * 5) != 0) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("app mission: an accepted upload is answered pending, flies from its effective time") {
  const sim::Scenario s = paper();
  const AppConfig c = sim::app_config(s, 1, can::FrameMode::kClassic);
  Bench a(c), never(c);
  const time_us effective = a.t + 300000;  // the fourth step from now
  const Image u = image_of(route_mission(11, effective));
  a.upload(u, 11);
  a.collect();  // the answer goes out at once, before any step
  REQUIRE(a.acks.size() == 1);
  REQUIRE(a.acks[0].mission_id == 11);
  REQUIRE(a.acks[0].reason == 0);
  REQUIRE(a.acks[0].state == MissionState::kPending);
  REQUIRE(a.app.counters().mission.parts == mission_part_count(u.size));
  for (int k = 0; k < 3; ++k) {
    a.period();
    never.period();
  }
  // Before its effective time the helix is flown, as by a vehicle that never got the upload.
  REQUIRE(same_forces(a.forces, never.forces));
  REQUIRE(a.app.controller().config().reference.kind == PathKind::kHelix);
  a.period();
  never.period();
  REQUIRE(a.acks.size() == 2);
  REQUIRE(a.acks[1].state == MissionState::kActive);
  REQUIRE(a.app.counters().mission.swaps == 1);
  const ReferencePath& flown = a.app.controller().config().reference;
  REQUIRE(flown.kind == PathKind::kRoute);
  REQUIRE(std::memcmp(&flown.route, &a.app.missions().pending_path().route, sizeof flown.route) ==
          0);
  REQUIRE(a.app.config().controller.reference.kind == PathKind::kRoute);
  REQUIRE(a.app.controller().config().offset_changes.count == 1);
  REQUIRE_FALSE(
      std::memcmp(a.forces.back().data(), never.forces.back().data(), sizeof(real_t) * 5) == 0);
  // The same upload again (an answer lost): active, nothing changes.
  a.upload(u, 11);
  a.collect();
  REQUIRE(a.acks.size() == 3);
  REQUIRE(a.acks[2].state == MissionState::kActive);
  REQUIRE(a.app.counters().mission.swaps == 1);
}

TEST_CASE("app mission: parts out of order, repeated, for another vehicle or incomplete") {
  const sim::Scenario s = paper();
  Bench a(sim::app_config(s, 2, can::FrameMode::kFd));
  const Image u = image_of(route_mission(5, 0));
  const std::size_t n = mission_part_count(u.size);
  REQUIRE(n > 3);
  // For vehicle 0 only: not ours.
  a.upload(u, 5, 0);
  a.collect();
  REQUIRE(a.acks.empty());
  REQUIRE(a.app.counters().mission.other_target == n);
  // Half of another upload, then this one in reverse order with a repeat: the half is answered
  // incomplete, the repeat counted, the reversed upload accepted.
  const Image other = image_of(route_mission(6, 0));
  a.send_part(other, 6, 0);
  a.send_part(other, 6, 1);
  for (std::size_t k = n; k-- > 0;) {
    a.send_part(u, 5, k);
    if (k == n / 2) a.send_part(u, 5, k);
  }
  a.collect();
  REQUIRE(a.acks.size() == 2);
  REQUIRE(a.acks[0].mission_id == 6);
  REQUIRE(a.acks[0].reason == static_cast<std::uint8_t>(MissionReason::kIncomplete));
  REQUIRE(a.acks[0].state == MissionState::kRefused);
  REQUIRE(a.acks[1].mission_id == 5);
  REQUIRE(a.acks[1].reason == 0);
  REQUIRE(a.acks[1].state == MissionState::kPending);
  const MissionRxCounters& rx = a.app.counters().mission;
  REQUIRE(rx.incomplete == 1);
  REQUIRE(rx.duplicate == 1);
  REQUIRE(rx.accepted == 1);
  a.period();  // effective 0: the next step flies it
  REQUIRE(a.app.controller().config().reference.kind == PathKind::kRoute);
}

TEST_CASE("app mission: a part short of full that is not the last, and an oversize upload") {
  MissionReceiver rx;
  rx.reset();
  const sim::Scenario s = paper();
  const AppConfig c = sim::app_config(s, 1, can::FrameMode::kFd);
  MissionAck acks[2];
  MissionUploadPart p;
  p.mission_id = 3;
  p.parts = 3;
  p.part = 0;
  p.length = 20;  // not the last: must be full
  REQUIRE(rx.on_part(p, 1, c.controller, acks) == 0);
  REQUIRE(rx.counters().short_part == 1);
  p.parts = static_cast<std::uint8_t>(MissionReceiver::kMaxParts + 1);
  p.length = 44;
  REQUIRE(rx.on_part(p, 1, c.controller, acks) == 0);
  REQUIRE(rx.counters().oversize == 1);
  p.part = static_cast<std::uint8_t>(p.parts - 1);  // its last part: refused as malformed
  p.length = 1;
  REQUIRE(rx.on_part(p, 1, c.controller, acks) == 1);
  REQUIRE(acks[0].reason == static_cast<std::uint8_t>(MissionReason::kMalformed));
  REQUIRE(acks[0].state == MissionState::kRefused);
  REQUIRE(rx.counters().oversize == 2);
  REQUIRE_FALSE(rx.has_pending());
}

TEST_CASE("app mission: each refusal gives its reason and the vehicle keeps its last good one") {
  const sim::Scenario s = paper();
  const AppConfig c = sim::app_config(s, 1, can::FrameMode::kClassic);
  const auto path_detail = [](PathStatus p) { return static_cast<std::uint8_t>(p); };
  struct Case {
    const char* what;
    std::uint16_t id;
    Image image;
    MissionReason reason;
    std::uint8_t detail;
  };
  std::vector<Case> cases;
  {
    Mission m = route_mission(21, 0);  // a 175 deg corner
    m.route.x[2] = R(30);
    m.route.y[2] = static_cast<real_t>(120.0 * std::tan(5.0 * 3.14159265358979 / 180.0));
    m.route.count = 3;
    cases.push_back({"too sharp a corner", 21, image_of(m), MissionReason::kPath,
                     path_detail(PathStatus::kCornerTooSharp)});
  }
  {
    Mission m = route_mission(22, 0);  // radius 4 m at 1.2 m/s: 0.3 rad/s > 0.8 x 0.3 rad/s
    m.route.turn_radius = R(4);
    m.route.ramp_length = R(2);
    cases.push_back({"a turn too tight for the yaw-rate box", 22, image_of(m), MissionReason::kPath,
                     path_detail(PathStatus::kTurnRateAboveBox)});
  }
  {
    Mission m = route_mission(23, 0);  // 1.7 m/s > 0.8 x 2 m/s
    m.route.law.cruise_speed = R(1.7);
    cases.push_back({"a speed above the box", 23, image_of(m), MissionReason::kPath,
                     path_detail(PathStatus::kSpeedAboveBox)});
  }
  {
    Mission m = route_mission(24, 0);
    m.route.y[1] = std::numeric_limits<real_t>::quiet_NaN();
    cases.push_back({"a non-finite waypoint", 24, image_of(m), MissionReason::kPath,
                     path_detail(PathStatus::kNonFinite)});
  }
  {
    Image u = image_of(route_mission(25, 0));
    u.bytes[40] = static_cast<std::uint8_t>(u.bytes[40] ^ 0x10);  // one bit of the route
    cases.push_back({"a bad CRC", 25, u, MissionReason::kCrc, 0});
  }
  const Image good = image_of(route_mission(20, 0));
  for (const Case& k : cases) {
    INFO(k.what);
    Bench a(c), kept(c);
    // Both fly the good mission first.
    a.upload(good, 20);
    kept.upload(good, 20);
    for (int p = 0; p < 3; ++p) {
      a.period();
      kept.period();
    }
    REQUIRE(a.app.controller().config().reference.kind == PathKind::kRoute);
    a.acks.clear();
    a.upload(k.image, k.id);
    a.collect();
    REQUIRE(a.acks.size() == 1);
    REQUIRE(a.acks[0].reason == static_cast<std::uint8_t>(k.reason));
    REQUIRE(a.acks[0].detail == k.detail);
    REQUIRE(a.acks[0].state == MissionState::kRefused);
    REQUIRE(a.app.counters().mission.refused == 1);
    for (int p = 0; p < 5; ++p) {
      a.period();
      kept.period();
    }
    REQUIRE(same_forces(a.forces, kept.forces));
    REQUIRE(a.app.counters().mission.swaps == 1);
  }
}
