#include "sim_host/scenario/faults_table.hpp"

#include <cmath>

#include "sim_host/scenario/scenario.hpp"
#include "sim_host/scenario/table_reader.hpp"

namespace auv::sim {
namespace {

std::string fmt(double v) {
  return TableReader::fmt(v);
}

}  // namespace

std::vector<FaultSpec> read_faults(const std::string& file, const toml::node& faults,
                                   std::size_t vehicles) {
  const toml::array* a = faults.as_array();
  if (a == nullptr || !a->is_array_of_tables()) {
    throw ScenarioError(file + ": field 'faults': expected [[faults]] tables");
  }
  std::vector<FaultSpec> out;
  for (std::size_t n = 0; n < a->size(); ++n) {
    TableReader r(file, *a->get(n)->as_table(), "faults[" + std::to_string(n) + "]");
    FaultSpec f;
    const std::string kind = r.string("kind");
    if (!parse_fault_kind(kind, &f.kind)) {
      r.fail("kind", "unknown fault \"" + kind + "\"; expected one of: " + kFaultKindNames);
    }
    f.vehicle =
        static_cast<std::size_t>(r.integer("vehicle", 1, static_cast<std::int64_t>(vehicles))) - 1;
    f.start = r.in_range("start", 0.0, 1e6);
    f.end = r.in_range("end", 0.0, 1e6);
    if (!(f.end > f.start)) r.fail("end", "expected a time after start (" + fmt(f.start) + " s)");
    switch (f.kind) {
      case FaultKind::kNavJump:
        f.magnitude = r.vec5("magnitude");
        if (r.has("every")) f.every = static_cast<std::uint32_t>(r.integer("every", 1, 100000));
        break;
      case FaultKind::kNavBias:
        f.magnitude = r.vec5("magnitude");
        break;
      case FaultKind::kNavDelay:
        f.steps = static_cast<std::uint32_t>(r.integer("steps", 1, 1000));
        break;
      case FaultKind::kBroadcastLoss:
        f.probability = r.has("probability") ? r.in_range("probability", 0.0, 1.0) : 1.0;
        if (r.has("burst")) f.burst = static_cast<std::uint32_t>(r.integer("burst", 1, 10000));
        break;
      case FaultKind::kBroadcastDelay:
        f.steps = static_cast<std::uint32_t>(r.integer("steps", 1, 100));
        break;
      case FaultKind::kThrusterStuck:
        f.axis = static_cast<int>(r.integer("axis", 0, 4));
        f.value = r.in_range("value", -1e5, 1e5);
        break;
      case FaultKind::kThrusterWeak:
        f.axis = static_cast<int>(r.integer("axis", 0, 4));
        f.scale = r.in_range("scale", 0.0, 1.0);
        break;
      case FaultKind::kSolverCaps:
        if (r.has("iterations"))
          f.iterations = static_cast<std::uint16_t>(r.integer("iterations", 1, 100));
        break;
      case FaultKind::kStepOverrun:
        if (r.has("every")) f.every = static_cast<std::uint32_t>(r.integer("every", 1, 100000));
        break;
      case FaultKind::kNodeStop:
        if (r.has("grace")) {
          f.grace = r.in_range("grace", 0.0, 1e6);
          if (!(f.grace > 0)) r.fail("grace", "expected a time > 0 s");
        }
        break;
      default:
        break;
    }
    r.finish("kind \"" + kind + "\"");
    out.push_back(f);
  }
  return out;
}

std::vector<FleetEvent> read_fleet_events(const std::string& file, const toml::node& events,
                                          std::size_t vehicles, double duration, double z_min,
                                          double z_max, double theta_max) {
  const toml::array* a = events.as_array();
  if (a == nullptr || !a->is_array_of_tables()) {
    throw ScenarioError(file + ": field 'fleet_event': expected [[fleet_event]] tables");
  }
  std::vector<FleetEvent> out;
  std::vector<double> last_at(vehicles, -1.0);
  std::vector<int> last_kind(vehicles, -1);
  for (std::size_t n = 0; n < a->size(); ++n) {
    TableReader r(file, *a->get(n)->as_table(), "fleet_event[" + std::to_string(n) + "]");
    FleetEvent e;
    const std::string kind = r.string("kind");
    if (kind == "lost") {
      e.kind = FleetEventKind::kLost;
    } else if (kind == "joins") {
      e.kind = FleetEventKind::kJoins;
    } else {
      r.fail("kind", "unknown fleet event \"" + kind + "\"; expected one of: lost, joins");
    }
    e.vehicle =
        static_cast<std::size_t>(r.integer("vehicle", 1, static_cast<std::int64_t>(vehicles))) - 1;
    e.at = r.in_range("at", 0.0, duration);
    if (!(e.at < duration))
      r.fail("at", "expected a time before the end (" + fmt(duration) + " s)");
    const std::size_t i = e.vehicle;
    if (!(e.at > last_at[i])) {
      r.fail("at", "expected a time after vehicle " + std::to_string(i + 1) +
                       "'s previous event (" + fmt(last_at[i]) + " s)");
    }
    const int k = static_cast<int>(e.kind);
    if (last_kind[i] == k) {
      r.fail("kind", "vehicle " + std::to_string(i + 1) + " is already " +
                         (e.kind == FleetEventKind::kLost ? "lost" : "in the fleet") +
                         " (events alternate lost / joins)");
    }
    if (e.kind == FleetEventKind::kJoins && r.has("pose")) {
      e.has_pose = true;
      e.pose = r.vec5("pose");
      if (!(e.pose[2] >= z_min && e.pose[2] <= z_max)) {
        r.fail("pose", "depth " + fmt(e.pose[2]) + " outside [" + fmt(z_min) + ", " + fmt(z_max) +
                           "] (limits)");
      }
      if (!(std::fabs(e.pose[3]) <= theta_max)) {
        r.fail("pose", "pitch " + fmt(e.pose[3]) + " outside the pitch box " + fmt(theta_max));
      }
    }
    r.finish("kind \"" + kind + "\"");
    last_at[i] = e.at;
    last_kind[i] = k;
    out.push_back(e);
  }
  return out;
}

}  // namespace auv::sim
