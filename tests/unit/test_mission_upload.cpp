// The mission image a mission computer uploads (firmware/mission/mission_image.hpp): round
// trip bit for bit, every transport refusal (CRC, version, counts, size) and every mission
// refusal the issue names (too sharp a corner, a speed above the box, a non-finite waypoint),
// each with its reason code, and the last good path and schedule left untouched on refusal.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "firmware/control/formation_controller.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/mission/mission_image.hpp"
#include "firmware/protocol/crc16.hpp"
#include "tests/support/mission_fixture.hpp"

using namespace auv;

namespace {

Mission test_mission() {
  return test::diamond_to_line_mission(7, 0, 0);
}

ControllerConfig vehicle(std::uint8_t i) {
  ControllerConfig c;
  REQUIRE(paper_controller_config(i, &c) == Status::kOk);
  return c;
}

using Upload = test::MissionBytes;
Upload encoded(const Mission& m) {
  return test::image_of(m);
}

// Decode and check as a vehicle does; the path and schedule it flies stay as they were unless
// the mission is accepted.
MissionVerdict upload(const Upload& u, const ControllerConfig& c, ReferencePath* path,
                      OffsetSchedule* schedule) {
  Mission got;
  const MissionVerdict d = decode_mission(u.bytes.data(), u.size, &got);
  if (d.reason != MissionReason::kOk) return d;
  return check_mission(got, c, path, schedule);
}

bool same_bits(real_t a, real_t b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST_CASE("mission image: round trip bit for bit, size from the counts") {
  const Mission m = test_mission();
  const Upload u = encoded(m);
  REQUIRE(u.size == kMissionHeaderBytes + 4 * 16 + 2 * 16 + (16 + 4 * 40) + 2);
  Mission back;
  REQUIRE(decode_mission(u.bytes.data(), u.size, &back).reason == MissionReason::kOk);
  REQUIRE(back.id == m.id);
  REQUIRE(back.effective == m.effective);
  REQUIRE(back.fleet == m.fleet);
  REQUIRE(back.route.count == m.route.count);
  for (std::size_t k = 0; k < m.route.count; ++k) {
    REQUIRE(same_bits(back.route.x[k], m.route.x[k]));
    REQUIRE(same_bits(back.route.y[k], m.route.y[k]));
  }
  REQUIRE(same_bits(back.route.law.cruise_speed, m.route.law.cruise_speed));
  REQUIRE(same_bits(back.change[0].duration, m.change[0].duration));
  for (std::size_t v = 0; v < m.fleet; ++v)
    REQUIRE(back.change[0].offset[v] == m.change[0].offset[v]);
  // A buffer one byte short refuses to encode.
  std::array<std::uint8_t, kMissionMaxBytes> small{};
  REQUIRE(encode_mission(m, small.data(), u.size - 1) == 0);
}

TEST_CASE("mission image: a good mission is accepted by every vehicle of the fleet") {
  const Upload u = encoded(test_mission());
  for (std::uint8_t i = 0; i < kPaperVehicleCount; ++i) {
    const ControllerConfig c = vehicle(i);
    ReferencePath path = c.reference;
    OffsetSchedule schedule;
    const MissionVerdict v = upload(u, c, &path, &schedule);
    INFO("vehicle " << int(i) << ": " << to_string(v.reason));
    REQUIRE(v.reason == MissionReason::kOk);
    REQUIRE(path.kind == PathKind::kRoute);
    REQUIRE(schedule.count == 1);
    // Its own new offset, and the relative offsets of its neighbour slots.
    REQUIRE(schedule.change[0].offset == test_mission().change[0].offset[i]);
    for (std::uint8_t n = 0; n < c.neighbours.count; ++n) {
      const Vec5 d = test_mission().change[0].offset[i] -
                     test_mission().change[0].offset[c.neighbours.index[n]];
      REQUIRE(schedule.change[0].relative[n] == d);
    }
    // What the controller would be configured with is a valid configuration.
    ControllerConfig next = c;
    next.reference = path;
    next.offset_changes = schedule;
    static FormationController fc;  // (64 KiB: not on the stack)
    REQUIRE(fc.configure(next) == Status::kOk);
  }
}

TEST_CASE("mission refusals: each with its reason code, the last good mission untouched") {
  const ControllerConfig c = vehicle(1);
  const ReferencePath last_path = c.reference;  // the helix it flies
  auto refused = [&](const Upload& u, MissionReason reason, std::uint8_t detail) {
    ReferencePath path = last_path;
    OffsetSchedule schedule;
    const MissionVerdict v = upload(u, c, &path, &schedule);
    INFO(to_string(v.reason) << " detail " << int(v.detail));
    REQUIRE(v.reason == reason);
    REQUIRE(v.detail == detail);
    REQUIRE(path.kind == PathKind::kHelix);  // still the last good path
    REQUIRE(std::memcmp(&path.helix, &last_path.helix, sizeof path.helix) == 0);
    REQUIRE(schedule.count == 0);
  };
  const auto path_reason = [](PathStatus s) { return static_cast<std::uint8_t>(s); };

  SECTION("too sharp a corner for the velocity box: 175 deg") {
    Mission m = test_mission();
    m.route.x[2] = R(0);
    m.route.y[2] = static_cast<real_t>(120.0 * std::tan(5.0 * 3.14159265358979 / 180.0));
    m.route.count = 3;
    refused(encoded(m), MissionReason::kPath, path_reason(PathStatus::kCornerTooSharp));
  }
  SECTION("a turn too tight for the yaw-rate box (radius 4 m at 1.2 m/s: 0.3 > 0.24 rad/s)") {
    Mission m = test_mission();
    m.route.turn_radius = R(4);
    m.route.ramp_length = R(2);
    refused(encoded(m), MissionReason::kPath, path_reason(PathStatus::kTurnRateAboveBox));
  }
  SECTION("a speed above the box: 1.7 m/s > 0.8 x 2 m/s") {
    Mission m = test_mission();
    m.route.law.cruise_speed = R(1.7);
    refused(encoded(m), MissionReason::kPath, path_reason(PathStatus::kSpeedAboveBox));
  }
  SECTION("a non-finite waypoint") {
    Mission m = test_mission();
    m.route.x[1] = std::numeric_limits<real_t>::quiet_NaN();
    refused(encoded(m), MissionReason::kPath, path_reason(PathStatus::kNonFinite));
    m = test_mission();
    m.route.y[3] = std::numeric_limits<real_t>::infinity();
    refused(encoded(m), MissionReason::kPath, path_reason(PathStatus::kNonFinite));
  }
  SECTION("a formation change faster than the offset bounds") {
    Mission m = test_mission();
    m.change[0].duration = R(5);
    refused(encoded(m), MissionReason::kSchedule,
            static_cast<std::uint8_t>(ScheduleStatus::kTooFast));
  }
  SECTION("a fleet that does not cover the vehicle") {
    Mission m = test_mission();
    m.fleet = 1;
    refused(encoded(m), MissionReason::kFleet, 0);
  }
  SECTION("a bad CRC: any one bit flipped anywhere") {
    const Upload good = encoded(test_mission());
    for (std::size_t byte = 0; byte < good.size; ++byte) {
      for (int bit = 0; bit < 8; ++bit) {
        Upload u = good;
        u.bytes[byte] = static_cast<std::uint8_t>(u.bytes[byte] ^ (1u << bit));
        refused(u, MissionReason::kCrc, 0);
      }
    }
  }
  SECTION("an unknown version, counts above their maxima, a size not matching the counts") {
    auto reseal = [](Upload u) {  // a well-formed CRC over altered contents
      const std::uint16_t crc = can::crc16(u.bytes.data(), u.size - 2);
      u.bytes[u.size - 2] = static_cast<std::uint8_t>(crc >> 8);
      u.bytes[u.size - 1] = static_cast<std::uint8_t>(crc & 0xFF);
      return u;
    };
    Upload u = encoded(test_mission());
    u.bytes[0] = 2;
    refused(reseal(u), MissionReason::kUnknownVersion, 0);
    u = encoded(test_mission());
    u.bytes[12] = static_cast<std::uint8_t>(kMaxWaypoints + 1);  // waypoint count
    refused(reseal(u), MissionReason::kMalformed, 0);
    u = encoded(test_mission());
    u.bytes[11] = static_cast<std::uint8_t>(kMaxVehicles + 1);  // fleet
    refused(reseal(u), MissionReason::kMalformed, 0);
    u = encoded(test_mission());
    u.bytes[14] = 0;  // no change, but the bytes of one follow
    refused(reseal(u), MissionReason::kMalformed, 0);
    u = encoded(test_mission());
    u.size -= 8;  // a part missing at the end
    refused(reseal(u), MissionReason::kMalformed, 0);
    Upload tiny;
    tiny.size = 3;
    refused(tiny, MissionReason::kMalformed, 0);
  }
}
