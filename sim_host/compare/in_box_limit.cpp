#include "sim_host/compare/in_box_limit.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "firmware/reference/path.hpp"
#include "sim_host/runner/fleet.hpp"
#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {
namespace {

// FNV-1a over the text of the values, printed to 6 significant digits so the double and float
// builds (whose reference parameters are rounded to real_t) agree.
class Hash {
 public:
  void add(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g;", v);
    for (const char* p = buf; *p != '\0'; ++p) {
      h_ ^= static_cast<unsigned char>(*p);
      h_ *= 1099511628211ull;
    }
  }
  template <class V>
  void add_all(const V& v) {
    for (int k = 0; k < v.size(); ++k) add(static_cast<double>(v[k]));
  }
  std::string hex() const {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
    return buf;
  }

 private:
  std::uint64_t h_ = 14695981039346656037ull;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) f.push_back(item);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

}  // namespace

std::string limit_fingerprint(const Scenario& s, std::size_t vehicle) {
  Hash h;
  const PlantSpec p = plant_spec(s, vehicle);
  h.add_all(p.model.mass);
  h.add_all(p.model.d_lin);
  h.add_all(p.model.d_quad);
  h.add(p.model.restoring);
  h.add_all(p.disturbance.bias);
  h.add_all(p.disturbance.amplitude);
  h.add_all(p.disturbance.angular_rate);
  h.add_all(p.tau_max);
  h.add_all(p.current.mean);
  h.add_all(p.current.amplitude);
  h.add(p.current.period);
  h.add(p.current.phase);
  h.add_all(s.vehicles[vehicle].eta0);
  // The moving slot. A helix by its parameters (printed to 6 digits, so the float and double
  // builds agree); a route sampled, which covers every parameter without listing them (in a
  // float build its samples may differ in the 6th digit, so a route's limit is matched in the
  // build that computed it).
  const ControllerConfig c = controller_config(s, vehicle);
  h.add_all(c.offset);
  if (c.reference.kind == PathKind::kHelix) {
    const HelixParams& hp = c.reference.helix;
    for (real_t v : {hp.radius, hp.angular_rate, hp.climb_rate, hp.x_centre, hp.y_centre, hp.z0})
      h.add(static_cast<double>(v));
  } else {
    for (double t : {0.0, 7.3, 31.7, 120.0}) {
      const ReferenceSample r = reference_at(c.reference, static_cast<real_t>(t));
      h.add_all(r.eta);
      h.add_all(r.eta_dot);
    }
  }
  h.add_all(s.nu_max);
  h.add_all(s.tau_max);
  h.add(s.z_min);
  h.add(s.z_max);
  h.add(s.theta_max);
  return h.hex();
}

std::string limit_file_for(const std::string& scenario_path) {
  const std::filesystem::path p(scenario_path);
  return (p.parent_path() / "limits" / (p.stem().string() + ".csv")).string();
}

std::string limit_file_header() {
  return "fingerprint,seed,vehicle,t_min_s,status,intervals,hold_s,state_defect,velocity_excess,"
         "band_excess";
}

std::string limit_row_csv(const LimitRow& r) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s,%lld,%zu,%.4f,%s,%d,%.3g,%.3g,%.3g,%.3g",
                r.fingerprint.c_str(), r.seed, r.vehicle, r.time, r.status.c_str(), r.intervals,
                r.hold, r.state_defect, r.velocity_excess, r.band_excess);
  return buf;
}

std::vector<LimitRow> read_limit_file(const std::string& path) {
  std::vector<LimitRow> rows;
  std::ifstream in(path);
  if (!in) return rows;
  std::string line;
  int n = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != limit_file_header()) {
        throw std::runtime_error(path + ":" + std::to_string(n) + ": expected the header \"" +
                                 limit_file_header() + "\"");
      }
      header = true;
      continue;
    }
    const std::vector<std::string> f = split(line);
    if (f.size() != 10) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected 10 fields, got " +
                               std::to_string(f.size()));
    }
    LimitRow r;
    const char* field = "fingerprint";
    try {
      r.fingerprint = f[0];
      if (r.fingerprint.size() != 16) throw std::invalid_argument("16 hex digits");
      field = "seed";
      r.seed = std::stoll(f[1]);
      field = "vehicle";
      const long v = std::stol(f[2]);
      if (v < 1) throw std::invalid_argument(">= 1");
      r.vehicle = static_cast<std::size_t>(v);
      field = "t_min_s";
      r.time = std::stod(f[3]);
      if (!std::isfinite(r.time) || r.time <= 0) throw std::invalid_argument("> 0");
      r.status = f[4];
      field = "intervals";
      r.intervals = std::stoi(f[5]);
      field = "hold_s";
      r.hold = std::stod(f[6]);
      field = "state_defect";
      r.state_defect = std::stod(f[7]);
      field = "velocity_excess";
      r.velocity_excess = std::stod(f[8]);
      field = "band_excess";
      r.band_excess = std::stod(f[9]);
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": field '" + field +
                               "': expected a number (" + e.what() + ")");
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<double> vehicle_limits(const Scenario& s, const std::vector<LimitRow>& rows) {
  std::vector<double> t(s.vehicles.size(), std::nan(""));
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    const std::string fp = limit_fingerprint(s, i);
    for (const LimitRow& r : rows) {
      if (r.vehicle == i + 1 && r.fingerprint == fp &&
          (r.status == "optimal" || r.status == "acceptable")) {
        t[i] = r.time;
      }
    }
  }
  return t;
}

}  // namespace auv::sim
