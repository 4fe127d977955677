#include "firmware/mission/mission_image.hpp"

#include <cstring>

#include "firmware/protocol/crc16.hpp"

namespace auv {
namespace {

// Little-endian writer and reader over a fixed buffer; both stop at its end (ok() false).
class Writer {
 public:
  Writer(std::uint8_t* buf, std::size_t cap) : buf_(buf), cap_(cap) {}
  void u(std::uint64_t v, std::size_t bytes) {
    if (pos_ + bytes > cap_) {
      ok_ = false;
      return;
    }
    for (std::size_t b = 0; b < bytes; ++b)
      buf_[pos_ + b] = static_cast<std::uint8_t>(v >> (8 * b));
    pos_ += bytes;
  }
  void f(real_t v) {
    const double d = static_cast<double>(v);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &d, sizeof bits);
    u(bits, 8);
  }
  bool ok() const { return ok_; }
  std::size_t size() const { return pos_; }

 private:
  std::uint8_t* buf_;
  std::size_t cap_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(const std::uint8_t* buf, std::size_t n) : buf_(buf), n_(n) {}
  std::uint64_t u(std::size_t bytes) {
    if (pos_ + bytes > n_) {
      ok_ = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t b = 0; b < bytes; ++b)
      v |= static_cast<std::uint64_t>(buf_[pos_ + b]) << (8 * b);
    pos_ += bytes;
    return v;
  }
  real_t f() {
    const std::uint64_t bits = u(8);
    double d = 0;
    std::memcpy(&d, &bits, sizeof d);
    return static_cast<real_t>(d);
  }
  bool ok() const { return ok_; }

 private:
  const std::uint8_t* buf_;
  std::size_t n_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

bool counts_fit(std::uint8_t fleet, std::uint8_t waypoints, std::uint8_t knots,
                std::uint8_t changes) {
  return fleet <= kMaxMissionFleet && waypoints <= kMaxWaypoints && knots <= kMaxDepthKnots &&
         changes <= kMaxFormationChanges;
}

std::size_t image_size(std::uint8_t fleet, std::uint8_t waypoints, std::uint8_t knots,
                       std::uint8_t changes) {
  return kMissionHeaderBytes + static_cast<std::size_t>(waypoints) * 16 +
         static_cast<std::size_t>(knots) * 16 +
         static_cast<std::size_t>(changes) * (16 + static_cast<std::size_t>(fleet) * 40) + 2;
}

}  // namespace

const char* to_string(MissionReason r) {
  switch (r) {
    case MissionReason::kOk:
      return "ok";
    case MissionReason::kCrc:
      return "mission CRC mismatch";
    case MissionReason::kUnknownVersion:
      return "unknown mission layout version";
    case MissionReason::kMalformed:
      return "malformed mission (count above its maximum or size not matching the counts)";
    case MissionReason::kFleet:
      return "the mission's fleet does not cover this vehicle or its neighbours";
    case MissionReason::kPath:
      return "path refused";
    case MissionReason::kSchedule:
      return "formation changes refused";
    case MissionReason::kIncomplete:
      return "upload incomplete (parts missing)";
  }
  return "unknown";
}

std::size_t mission_image_size(const Mission& m) {
  if (!counts_fit(m.fleet, m.route.count, m.route.depth.count, m.change_count)) return 0;
  return image_size(m.fleet, m.route.count, m.route.depth.count, m.change_count);
}

std::size_t encode_mission(const Mission& m, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = mission_image_size(m);
  if (size == 0 || size > cap) return 0;
  Writer w(buf, cap);
  w.u(m.version, 1);
  w.u(m.id, 2);
  w.u(m.effective, 8);
  w.u(m.fleet, 1);
  w.u(m.route.count, 1);
  w.u(m.route.depth.count, 1);
  w.u(m.change_count, 1);
  w.f(m.route.turn_radius);
  w.f(m.route.ramp_length);
  w.f(m.route.law.cruise_speed);
  w.f(m.route.law.start_speed);
  w.f(m.route.law.ramp_time);
  for (std::size_t k = 0; k < m.route.count; ++k) {
    w.f(m.route.x[k]);
    w.f(m.route.y[k]);
  }
  for (std::size_t k = 0; k < m.route.depth.count; ++k) {
    w.f(m.route.depth.s[k]);
    w.f(m.route.depth.z[k]);
  }
  for (std::size_t c = 0; c < m.change_count; ++c) {
    w.f(m.change[c].start);
    w.f(m.change[c].duration);
    for (std::size_t v = 0; v < m.fleet; ++v) {
      for (int a = 0; a < 5; ++a) w.f(m.change[c].offset[v][a]);
    }
  }
  const std::uint16_t crc = can::crc16(buf, w.size());
  w.u(static_cast<std::uint64_t>(crc >> 8), 1);
  w.u(static_cast<std::uint64_t>(crc & 0xFF), 1);
  return w.ok() && w.size() == size ? size : 0;
}

MissionVerdict decode_mission(const std::uint8_t* buf, std::size_t n, Mission* out) {
  MissionVerdict v;
  // The CRC first: a corrupted image says nothing, its counts included. The CRC-16 of a
  // message followed by its own CRC (big-endian) is 0.
  if (n < kMissionHeaderBytes + 2 || can::crc16(buf, n) != 0) {
    v.reason = n < kMissionHeaderBytes + 2 ? MissionReason::kMalformed : MissionReason::kCrc;
    return v;
  }
  Reader r(buf, n - 2);
  out->version = static_cast<std::uint8_t>(r.u(1));
  if (out->version != kMissionVersion) {
    v.reason = MissionReason::kUnknownVersion;
    return v;
  }
  out->id = static_cast<std::uint16_t>(r.u(2));
  out->effective = r.u(8);
  out->fleet = static_cast<std::uint8_t>(r.u(1));
  out->route.count = static_cast<std::uint8_t>(r.u(1));
  out->route.depth.count = static_cast<std::uint8_t>(r.u(1));
  out->change_count = static_cast<std::uint8_t>(r.u(1));
  if (!counts_fit(out->fleet, out->route.count, out->route.depth.count, out->change_count) ||
      image_size(out->fleet, out->route.count, out->route.depth.count, out->change_count) != n) {
    v.reason = MissionReason::kMalformed;
    return v;
  }
  out->route.turn_radius = r.f();
  out->route.ramp_length = r.f();
  out->route.law.cruise_speed = r.f();
  out->route.law.start_speed = r.f();
  out->route.law.ramp_time = r.f();
  for (std::size_t k = 0; k < out->route.count; ++k) {
    out->route.x[k] = r.f();
    out->route.y[k] = r.f();
  }
  for (std::size_t k = 0; k < out->route.depth.count; ++k) {
    out->route.depth.s[k] = r.f();
    out->route.depth.z[k] = r.f();
  }
  for (std::size_t c = 0; c < out->change_count; ++c) {
    out->change[c].start = r.f();
    out->change[c].duration = r.f();
    for (std::size_t k = 0; k < out->fleet; ++k) {
      for (int a = 0; a < 5; ++a) out->change[c].offset[k][a] = r.f();
    }
  }
  if (!r.ok()) v.reason = MissionReason::kMalformed;  // (cannot happen: the size matched)
  return v;
}

MissionVerdict check_mission(const Mission& m, const ControllerConfig& c, ReferencePath* path,
                             OffsetSchedule* schedule) {
  MissionVerdict v;
  const NeighbourSet& ns = c.neighbours;
  if (m.change_count > 0) {
    bool covered = c.vehicle_index < m.fleet;
    for (std::size_t k = 0; k < ns.count && k < kMaxNeighbours; ++k) {
      covered = covered && ns.index[k] < m.fleet;
    }
    if (!covered) {
      v.reason = MissionReason::kFleet;
      return v;
    }
  }
  // This vehicle's schedule: its own new offset and its neighbour slots' relative offsets.
  OffsetSchedule s;
  s.count = m.change_count;
  for (std::size_t k = 0; k < m.change_count && k < kMaxFormationChanges; ++k) {
    const MissionChange& mc = m.change[k];
    OffsetChange& oc = s.change[k];
    oc.start = mc.start;
    oc.duration = mc.duration;
    oc.offset = mc.offset[c.vehicle_index];
    for (std::size_t n = 0; n < ns.count && n < kMaxNeighbours; ++n) {
      oc.relative[n] = mc.offset[c.vehicle_index] - mc.offset[ns.index[n]];
    }
  }
  const ScheduleStatus ss = validate(s, c.offset, ns.relative, ns.count, offset_bounds(c.limits));
  if (ss != ScheduleStatus::kOk) {
    v.reason = MissionReason::kSchedule;
    v.detail = static_cast<std::uint8_t>(ss);
    return v;
  }
  const PathStatus ps = build_route(m.route, path_limits(c.limits), path);
  if (ps != PathStatus::kOk) {
    v.reason = MissionReason::kPath;
    v.detail = static_cast<std::uint8_t>(ps);
    return v;
  }
  *schedule = s;
  return v;
}

}  // namespace auv
