#include "sim_host/scenario/faults_table.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {
namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

class EntryReader {
 public:
  EntryReader(const std::string& file, const toml::table& t, std::string prefix)
      : file_(file), t_(t), prefix_(std::move(prefix)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ScenarioError(file_ + ": field '" + prefix_ + "." + key + "': " + what);
  }
  bool has(const std::string& key) const { return t_.contains(key); }
  const toml::node& node(const std::string& key) {
    used_.insert(key);
    const toml::node* n = t_.get(key);
    if (n == nullptr) fail(key, "missing (required)");
    return *n;
  }
  double number(const std::string& key) {
    const toml::node& n = node(key);
    if (auto v = n.value_exact<double>()) {
      if (!std::isfinite(*v)) fail(key, "expected a finite number");
      return *v;
    }
    if (auto v = n.value_exact<int64_t>()) return static_cast<double>(*v);
    fail(key, "expected a number");
  }
  double in_range(const std::string& key, double lo, double hi) {
    const double v = number(key);
    if (!(v >= lo && v <= hi)) {
      fail(key, "expected a number in [" + fmt(lo) + ", " + fmt(hi) + "], got " + fmt(v));
    }
    return v;
  }
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
    const toml::node& n = node(key);
    auto v = n.value_exact<int64_t>();
    if (!v) fail(key, "expected an integer");
    if (*v < lo || *v > hi) {
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                    "], got " + std::to_string(*v));
    }
    return *v;
  }
  std::string string(const std::string& key) {
    const toml::node& n = node(key);
    auto v = n.value_exact<std::string>();
    if (!v) fail(key, "expected a string");
    return *v;
  }
  Eigen::Matrix<double, 5, 1> vec5(const std::string& key) {
    const toml::array* a = node(key).as_array();
    if (a == nullptr || a->size() != 5) fail(key, "expected an array of 5 numbers");
    Eigen::Matrix<double, 5, 1> out;
    for (std::size_t k = 0; k < 5; ++k) {
      const toml::node& e = *a->get(k);
      if (auto v = e.value_exact<double>()) {
        if (!std::isfinite(*v)) fail(key, "element " + std::to_string(k) + ": expected finite");
        out[static_cast<int>(k)] = *v;
      } else if (auto iv = e.value_exact<int64_t>()) {
        out[static_cast<int>(k)] = static_cast<double>(*iv);
      } else {
        fail(key, "element " + std::to_string(k) + ": expected a number");
      }
    }
    return out;
  }
  void finish(const std::string& kind) const {
    for (auto&& [k, v] : t_) {
      const std::string key(k.str());
      if (used_.count(key) == 0) fail(key, "unknown field (not valid for kind \"" + kind + "\")");
    }
  }

 private:
  const std::string& file_;
  const toml::table& t_;
  std::string prefix_;
  std::set<std::string> used_;
};

}  // namespace

std::vector<FaultSpec> read_faults(const std::string& file, const toml::node& faults,
                                   std::size_t vehicles) {
  const toml::array* a = faults.as_array();
  if (a == nullptr || !a->is_array_of_tables()) {
    throw ScenarioError(file + ": field 'faults': expected [[faults]] tables");
  }
  std::vector<FaultSpec> out;
  for (std::size_t n = 0; n < a->size(); ++n) {
    EntryReader r(file, *a->get(n)->as_table(), "faults[" + std::to_string(n) + "]");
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
    r.finish(kind);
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
    EntryReader r(file, *a->get(n)->as_table(), "fleet_event[" + std::to_string(n) + "]");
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
    r.finish(kind);
    last_at[i] = e.at;
    last_kind[i] = k;
    out.push_back(e);
  }
  return out;
}

}  // namespace auv::sim
