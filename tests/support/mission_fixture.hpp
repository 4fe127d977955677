// Missions for the upload tests: a 4-waypoint route (the Cortex-M7 build's maximum) with a
// 12 m turn radius, a speed ramp 0.6 -> 1.2 m/s over 20 s, a dive from 6 to 12 m over the first
// 100 m, and one diamond-to-line change at 180 s (a line abreast 8 m apart, blended over
// 125.2 s), and its encoded image.
#pragma once

#include <array>
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstdint>

#include "firmware/mission/mission_image.hpp"

namespace auv::test {

// The route's waypoints are (x0, 0), (x0 + 120, 0), (x0 + 120, 100), (x0 + 200, 180).
inline Mission diamond_to_line_mission(std::uint16_t id, time_us effective, double x0) {
  Mission m;
  m.id = id;
  m.effective = effective;
  m.fleet = 4;
  const double wx[] = {x0, x0 + 120, x0 + 120, x0 + 200};
  const double wy[] = {0, 0, 100, 180};
  m.route.count = 4;
  for (int i = 0; i < 4; ++i) {
    m.route.x[i] = static_cast<real_t>(wx[i]);
    m.route.y[i] = static_cast<real_t>(wy[i]);
  }
  m.route.turn_radius = R(12);
  m.route.ramp_length = R(6);
  m.route.law = TimeLaw{R(1.2), R(0.6), R(20)};
  m.route.depth.count = 2;
  m.route.depth.s[0] = R(0);
  m.route.depth.z[0] = R(-6);
  m.route.depth.s[1] = R(100);
  m.route.depth.z[1] = R(-12);
  m.change_count = 1;
  m.change[0].start = R(180);
  m.change[0].duration = R(125.2);
  for (std::uint8_t v = 0; v < 4; ++v) {
    m.change[0].offset[v] = Vec5::Zero();
    m.change[0].offset[v][kY] = static_cast<real_t>(-12.0 + 8.0 * v);
  }
  return m;
}

struct MissionBytes {
  std::array<std::uint8_t, kMissionMaxBytes> bytes{};
  std::size_t size = 0;
};

inline MissionBytes image_of(const Mission& m) {
  MissionBytes u;
  u.size = encode_mission(m, u.bytes.data(), u.bytes.size());
  REQUIRE(u.size == mission_image_size(m));
  REQUIRE(u.size > 0);
  return u;
}

}  // namespace auv::test
