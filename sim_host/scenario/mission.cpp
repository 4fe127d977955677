#include "sim_host/scenario/mission.hpp"

#include <cmath>

#include "sim_host/scenario/scenario.hpp"
#include "sim_host/scenario/table_reader.hpp"

namespace auv::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

void read_time_law(TableReader t, const PathLimits& lim, TimeLaw* law) {
  law->cruise_speed = static_cast<real_t>(t.positive("cruise_speed"));
  if (static_cast<double>(law->cruise_speed) > static_cast<double>(lim.speed_max)) {
    t.fail("cruise_speed", "expected at most " + TableReader::fmt(lim.speed_max) +
                               " m/s (the share of limits.velocity[0] a path may use), got " +
                               TableReader::fmt(law->cruise_speed));
  }
  law->start_speed = static_cast<real_t>(t.number_or("start_speed", law->cruise_speed));
  law->ramp_time = static_cast<real_t>(t.number_or("ramp_time", 0.0));
  t.finish();
}

void read_depth(TableReader& t, DepthProfile* d) {
  const toml::node& n = t.node("depth");
  if (n.is_array()) {
    const auto knots = t.rows("depth", 2);
    if (knots.empty() || knots.size() > kMaxDepthKnots) {
      t.fail("depth", "expected 1 to " + std::to_string(kMaxDepthKnots) + " [s, z] knots");
    }
    d->count = static_cast<std::uint8_t>(knots.size());
    for (std::size_t i = 0; i < knots.size(); ++i) {
      d->s[i] = static_cast<real_t>(knots[i][0]);
      d->z[i] = static_cast<real_t>(knots[i][1]);
    }
  } else {
    d->count = 1;
    d->s[0] = R(0);
    d->z[0] = static_cast<real_t>(t.number("depth"));
  }
}

// Which field a path refusal is about, so the message names it.
std::string field_of(PathStatus s) {
  switch (s) {
    case PathStatus::kSpeedAboveBox:
    case PathStatus::kSpeedTooLow:
    case PathStatus::kAccelerationAboveLimit:
      return "time_law";
    case PathStatus::kTurnRateAboveBox:
    case PathStatus::kLegTooShort:
    case PathStatus::kBadTurnGeometry:
      return "turn_radius";
    case PathStatus::kBadDepthProfile:
    case PathStatus::kDepthOutsideBox:
    case PathStatus::kClimbAboveBox:
      return "depth";
    default:
      return "waypoints";
  }
}

void read_path(TableReader t, const PathLimits& lim, MissionSpec* m) {
  m->has_path = true;
  m->path_type = t.string("type");
  RouteSpec& r = m->route;
  if (m->path_type == "line") {
    const auto ends = t.rows("waypoints", 2);
    if (ends.size() != 2) t.fail("waypoints", "a line has exactly 2 waypoints [x, y]");
  }
  if (m->path_type == "line" || m->path_type == "waypoints") {
    const auto wp = t.rows("waypoints", 2);
    if (wp.size() < 2 || wp.size() > kMaxWaypoints) {
      t.fail("waypoints", "expected 2 to " + std::to_string(kMaxWaypoints) +
                              " waypoints [x, y], got " + std::to_string(wp.size()));
    }
    r.count = static_cast<std::uint8_t>(wp.size());
    for (std::size_t i = 0; i < wp.size(); ++i) {
      r.x[i] = static_cast<real_t>(wp[i][0]);
      r.y[i] = static_cast<real_t>(wp[i][1]);
    }
  } else if (m->path_type == "lawnmower") {
    LawnmowerSpec l;
    const std::vector<double> o = t.numbers("origin", 2);
    l.x0 = static_cast<real_t>(o[0]);
    l.y0 = static_cast<real_t>(o[1]);
    l.heading = static_cast<real_t>(t.number_or("heading", 0.0) * kDeg);
    l.line_length = static_cast<real_t>(t.positive("line_length"));
    l.line_spacing = static_cast<real_t>(t.positive("line_spacing"));
    const double lines = t.number("lines");
    if (!(lines >= 1 && lines <= kMaxWaypoints / 2 && lines == std::floor(lines))) {
      t.fail("lines", "expected a whole number in [1, " + std::to_string(kMaxWaypoints / 2) +
                          "], got " + TableReader::fmt(lines));
    }
    l.line_count = static_cast<std::uint8_t>(lines);
    const std::string turn = t.has("first_turn") ? t.string("first_turn") : "left";
    if (turn != "left" && turn != "right") {
      t.fail("first_turn", "expected \"left\" or \"right\", got \"" + turn + "\"");
    }
    l.turn_left = turn == "left";
    const PathStatus ls = lawnmower_waypoints(l, &r);
    if (ls != PathStatus::kOk) t.fail("lines", std::string("survey refused: ") + to_string(ls));
  } else {
    t.fail("type",
           "expected \"line\", \"waypoints\" or \"lawnmower\", got \"" + m->path_type + "\"");
  }
  r.turn_radius = static_cast<real_t>(t.number_or("turn_radius", r.turn_radius));
  r.ramp_length = static_cast<real_t>(t.number_or("ramp_length", r.ramp_length));
  read_time_law(t.sub("time_law"), lim, &r.law);
  read_depth(t, &r.depth);
  t.finish();
  const PathStatus st = build_route(r, lim, &m->path);
  if (st != PathStatus::kOk) t.fail(field_of(st), std::string("path refused: ") + to_string(st));
}

// The offsets of a named shape, centred on the leader, rotated by `rotation` (deg).
std::vector<Vec5d> shape_offsets(TableReader& t, std::size_t n) {
  const std::string shape = t.string("shape");
  const double s = t.positive("spacing"), rot = t.number_or("rotation", 0.0) * kDeg;
  std::vector<Vec5d> out(n, Vec5d::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    const double c = static_cast<double>(i) - 0.5 * static_cast<double>(n - 1);
    double x = 0, y = 0;
    if (shape == "line") {  // abreast: across the x axis
      y = c * s;
    } else if (shape == "column") {
      x = -c * s;
    } else if (shape == "diamond") {
      if (n != 4)
        t.fail("shape", "a diamond has 4 vehicles, the scenario has " + std::to_string(n));
      const double a = static_cast<double>(i) * M_PI / 2;
      x = s * std::cos(a);
      y = s * std::sin(a);
    } else {
      t.fail("shape", "expected \"line\", \"column\" or \"diamond\", got \"" + shape + "\"");
    }
    out[i][0] = std::cos(rot) * x - std::sin(rot) * y;
    out[i][1] = std::sin(rot) * x + std::cos(rot) * y;
  }
  return out;
}

Vec5 to_real5(const Vec5d& v) {
  return v.cast<real_t>();
}

void read_changes(const std::string& file, const toml::table& root, const OffsetBounds& box,
                  const std::vector<Vec5d>& offsets0,
                  const std::vector<std::vector<double>>& adjacency, MissionSpec* m) {
  TableReader top(file, root, "");
  OffsetBounds b = box;
  if (root.contains("formation_transition")) {
    TableReader t = top.sub("formation_transition");
    b.speed_max = static_cast<real_t>(t.number_or("offset_speed_max", box.speed_max));
    b.accel_max = static_cast<real_t>(t.number_or("offset_accel_max", box.accel_max));
    if (!(b.speed_max > R(0)) || b.speed_max > box.speed_max) {
      t.fail("offset_speed_max", "expected in (0, " + TableReader::fmt(box.speed_max) +
                                     "] m/s (the speed box less the path's share)");
    }
    if (!(b.accel_max > R(0)) || b.accel_max > box.accel_max) {
      t.fail("offset_accel_max", "expected in (0, " + TableReader::fmt(box.accel_max) + "] m/s^2");
    }
    t.finish();
  }
  m->offset_speed_max = static_cast<double>(b.speed_max);
  m->offset_accel_max = static_cast<double>(b.accel_max);
  if (!root.contains("formation_change")) return;
  const toml::array* a = top.node("formation_change").as_array();
  if (a == nullptr || !a->is_array_of_tables()) {
    top.fail("formation_change", "expected [[formation_change]] tables");
  }
  if (a->size() > kMaxFormationChanges) {
    top.fail("formation_change", "expected at most " + std::to_string(kMaxFormationChanges) +
                                     " changes, got " + std::to_string(a->size()));
  }
  const std::size_t n = offsets0.size();
  const OffsetBounds rel{R(2) * b.speed_max, R(2) * b.accel_max};
  std::vector<Vec5d> before = offsets0;
  double free_from = 0.0;
  for (std::size_t c = 0; c < a->size(); ++c) {
    TableReader t(file, *a->get(c)->as_table(), "formation_change[" + std::to_string(c) + "]");
    FormationChangeSpec ch;
    ch.time = t.number("time");
    if (ch.time < free_from) {
      t.fail("time", "expected >= " + TableReader::fmt(free_from) +
                         " s (after the previous change has ended)");
    }
    if (t.has("offsets")) {
      for (const auto& row : t.rows("offsets", 5)) {
        Vec5d v;
        for (int k = 0; k < 5; ++k) v[k] = row[static_cast<std::size_t>(k)];
        ch.offsets.push_back(v);
      }
      if (ch.offsets.size() != n) {
        t.fail("offsets", "expected one [5 numbers] per vehicle (" + std::to_string(n) + ")");
      }
    } else {
      ch.offsets = shape_offsets(t, n);
    }
    t.finish();
    // The fleet's blend: long enough for every own and every relative offset change.
    double T = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      T = std::fmax(T, static_cast<double>(blend_duration(to_real5(ch.offsets[i] - before[i]), b)));
      for (std::size_t j = 0; j < n; ++j) {
        if (adjacency.size() != n || adjacency[i].size() != n || adjacency[i][j] == 0) continue;
        const Vec5d drel = (ch.offsets[i] - ch.offsets[j]) - (before[i] - before[j]);
        T = std::fmax(T, static_cast<double>(blend_duration(to_real5(drel), rel)));
      }
    }
    // Rounded up to 0.1 s (and a margin) so that the firmware's own check of the same numbers,
    // in float too, passes.
    ch.duration = std::fmax(0.1, std::ceil(T * 1.001 * 10.0) / 10.0);
    free_from = ch.time + ch.duration;
    before = ch.offsets;
    m->changes.push_back(ch);
  }
}

}  // namespace

void read_mission(const std::string& file, const toml::table& root, const PathLimits& lim,
                  const OffsetBounds& bounds, const std::vector<Vec5d>& offsets0,
                  const std::vector<std::vector<double>>& adjacency, MissionSpec* m) {
  if (root.contains("path")) {
    TableReader top(file, root, "");
    read_path(top.sub("path"), lim, m);
  }
  read_changes(file, root, bounds, offsets0, adjacency, m);
}

}  // namespace auv::sim
