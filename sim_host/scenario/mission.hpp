// A scenario's mission beyond the helix: the [path] table (a line, a waypoint route or a
// lawnmower survey, its time law and depth profile) and the formation changes
// ([formation_transition], [[formation_change]]). Read after [limits], so that the path is
// built and checked against the fleet's velocity box at load time (docs/scenario.md).
#pragma once

#include <toml++/toml.h>

#include <string>
#include <vector>

#include "firmware/formation/offset_schedule.hpp"
#include "firmware/reference/path.hpp"
#include "sim_host/plant/disturbance.hpp"

namespace auv::sim {

struct FormationChangeSpec {
  double time = 0.0;           // s, when the blend starts
  double duration = 0.0;       // s, the fleet's blend (from the bounds and the largest change)
  std::vector<Vec5d> offsets;  // new d_ir, one per vehicle
};

struct MissionSpec {
  bool has_path = false;
  std::string path_type;          // "line", "waypoints", "lawnmower"
  RouteSpec route{};              // the waypoints as the firmware receives them
  ReferencePath path{};           // built and validated route
  double offset_speed_max = 0.0;  // m/s, [formation_transition]
  double offset_accel_max = 0.0;  // m/s^2
  std::vector<FormationChangeSpec> changes;
};

// Reads [path], [formation_transition] and [[formation_change]] of `root` (absent tables leave
// *m empty). `lim`: what the path must stay inside; `bounds`: the box-derived maxima of an
// offset change (offset_bounds()); `offsets0`: the vehicles' initial d_ir; `adjacency`: a_ij
// (the blend must respect the bounds for every relative offset too). Throws ScenarioError
// "<file>: field '<path>': <problem>".
void read_mission(const std::string& file, const toml::table& root, const PathLimits& lim,
                  const OffsetBounds& bounds, const std::vector<Vec5d>& offsets0,
                  const std::vector<std::vector<double>>& adjacency, MissionSpec* m);

}  // namespace auv::sim
