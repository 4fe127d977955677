// Mission scenarios: [path] and formation changes load into the controllers' configuration,
// a route the fleet cannot fly is refused naming the field, and a controller refuses a path or
// a formation change outside its box.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/runner/fleet.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scenario_variant.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kDir = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/";

std::string variant(const std::string& base, const std::string& from, const std::string& to,
                    const std::string& tag) {
  return auv::test::scenario_variant(kDir + base, from, to, "mission_" + tag);
}

std::string error_of(const std::string& path) {
  return auv::test::load_error(path);
}

}  // namespace

TEST_CASE("mission scenarios load: the route, its time law and the formation change") {
  const Scenario l = load_scenario(kDir + "lawnmower4.toml");
  REQUIRE(l.mission.has_path);
  REQUIRE(l.mission.route.count == 8);
  REQUIRE(l.mission.path.kind == PathKind::kRoute);
  const Scenario w = load_scenario(kDir + "waypoint_diamond_to_line.toml");
  REQUIRE(w.mission.changes.size() == 1);
  // AUV 4 moves 20 m at 0.3 m/s: T >= 1.875 * 20 / 0.3 = 125 s (rounded up to 0.1 s).
  REQUIRE(w.mission.changes[0].duration == Approx(125.2));
  const ControllerConfig c = controller_config(w, 3);
  REQUIRE(c.reference.kind == PathKind::kRoute);
  REQUIRE(c.offset_changes.count == 1);
  REQUIRE(static_cast<double>(c.offset_changes.change[0].offset[kY]) == Approx(12));
  // Every vehicle's controller accepts its configuration.
  for (std::size_t i = 0; i < w.vehicles.size(); ++i) {
    FormationController fc;
    REQUIRE(fc.configure(controller_config(w, i)) == Status::kOk);
  }
  // The logged slot follows the blend: the old offset before, the new one after.
  REQUIRE(slot_offset(w, 3, 179.0)[kY] == Approx(-8));
  REQUIRE(slot_offset(w, 3, 306.0)[kY] == Approx(12));
  REQUIRE(slot_offset(w, 3, 180.0 + 125.2 / 2)[kY] == Approx(2).margin(1e-9));
}

TEST_CASE("a mission the fleet cannot fly is refused naming the field") {
  struct Case {
    const char* base;
    const char* from;
    const char* to;
    const char* expect;
  };
  const Case cases[] = {
      {"waypoint_diamond_to_line.toml", "turn_radius = 12.0", "turn_radius = 3.0",
       "field 'path.turn_radius': path refused: turn rate (speed / turn radius) above the yaw-rate "
       "box"},
      {"waypoint_diamond_to_line.toml", "cruise_speed = 1.2", "cruise_speed = 1.9",
       "field 'path.time_law.cruise_speed': expected at most 1.6"},
      {"waypoint_diamond_to_line.toml", "[120.0, 100.0]", "[120.0, nan]",
       "field 'path.waypoints': element 2: expected a finite number"},
      {"waypoint_diamond_to_line.toml", "[200.0, 180.0]", "[121.0, 1.0]",
       "field 'path.waypoints': path refused: corner sharper than 170 deg"},
      {"waypoint_diamond_to_line.toml", "[[0.0, -6.0], [100.0, -12.0]",
       "[[0.0, -6.0], [100.0, -150.0]",
       "field 'path.depth': path refused: depth outside the depth box"},
      {"waypoint_diamond_to_line.toml", "type = \"waypoints\"", "type = \"spiral\"",
       "field 'path.type': expected \"line\", \"waypoints\" or \"lawnmower\""},
      {"waypoint_diamond_to_line.toml", "ramp_time = 20.0", "ramp_time = 2.0",
       "field 'path.time_law': path refused: speed ramp accelerates faster than allowed"},
      {"waypoint_diamond_to_line.toml", "shape = \"line\"", "shape = \"circle\"",
       "field 'formation_change[0].shape': expected \"line\", \"column\" or \"diamond\""},
      {"waypoint_diamond_to_line.toml", "offset_speed_max = 0.3", "offset_speed_max = 0.9",
       "field 'formation_transition.offset_speed_max': expected in (0, 0.4]"},
      {"lawnmower4.toml", "lines = 4", "lines = 9",
       "field 'path.lines': expected a whole number in [1, 5], got 9"},
      {"lawnmower4.toml", "line_spacing = 40.0", "line_spacing = 20.0",
       "field 'path.turn_radius': path refused: leg too short for the turns at its ends"},
      {"lawnmower4.toml", "first_turn = \"left\"", "first_turn = \"up\"",
       "field 'path.first_turn': expected \"left\" or \"right\""},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string msg = error_of(variant(c.base, c.from, c.to, std::to_string(k++)));
    CAPTURE(c.to, msg);
    REQUIRE(msg.find(c.expect) != std::string::npos);
  }
}

TEST_CASE("a controller refuses a path or a formation change outside its box") {
  const Scenario w = load_scenario(kDir + "waypoint_diamond_to_line.toml");
  ControllerConfig c = controller_config(w, 0);
  FormationController fc;
  REQUIRE(fc.configure(c) == Status::kOk);
  ControllerConfig bad = c;
  bad.reference.route.law.cruise_speed = R(1.7);  // above 0.8 x 2 m/s
  REQUIRE(fc.configure(bad) == Status::kInvalidArgument);
  bad = c;
  bad.offset_changes.change[0].duration = R(20);  // 20 m in 20 s: far above 0.4 m/s
  REQUIRE(fc.configure(bad) == Status::kInvalidArgument);
}
