#include "sim_host/can_sil/vehicle_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "firmware/config/toml_lite.hpp"
#include "firmware/control/scheme.hpp"
#include "firmware/observer/observer_kind.hpp"
#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {
namespace {

// The double the firmware's TOML reader makes of `text` (false if it is not a number).
bool read_back(const std::string& text, double* out) {
  const std::string doc = "[t]\nk = " + text + "\n";
  struct Got {
    double v = 0;
    bool ok = false;
  } got;
  config::ConfigError error;
  const auto on_key = [](void* ctx, const char*, const char*, unsigned, const config::TomlValue& v,
                         config::ConfigError*) {
    auto* g = static_cast<Got*>(ctx);
    g->ok = v.kind == config::TomlKind::kInteger || v.kind == config::TomlKind::kFloat;
    g->v = v.number;
    return true;
  };
  if (!config::parse_toml(doc.data(), doc.size(), "number", on_key, nullptr, &got, &error)) {
    return false;
  }
  *out = got.v;
  return got.ok;
}

// `v` in a form the reader turns back into exactly v: the shortest round-trip decimal, or,
// should the reader round that differently, a longer one.
std::string exact(double v, const char* field) {
  if (!std::isfinite(v)) throw std::runtime_error(std::string(field) + ": not a finite number");
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  const std::string shortest(buf, r.ptr);
  std::string candidates[3] = {shortest, shortest, ""};
  if (shortest.find_first_of(".e") == std::string::npos) candidates[1] += ".0";  // -0 -> -0.0
  std::snprintf(buf, sizeof buf, "%.17g", v);
  candidates[2] = buf;
  for (const std::string& c : candidates) {
    double back = 0;
    if (read_back(c, &back) && std::memcmp(&back, &v, sizeof v) == 0) return c;
  }
  throw std::runtime_error(std::string(field) + ": " + shortest +
                           " does not survive the vehicle file's number reader");
}

std::string vec5(const Vec5& v, const char* field) {
  std::string s = "[";
  for (int k = 0; k < 5; ++k) {
    s += exact(static_cast<double>(v[k]), field);
    s += k < 4 ? ", " : "]";
  }
  return s;
}

std::string seconds(time_us t, const char* field) {
  return exact(static_cast<double>(t) / 1e6, field);
}

std::string quoted(const char* s) {
  return std::string("\"") + s + "\"";
}

// The configuration the scenario gives vehicle i, built in memory (what run_sil() uses).
config::VehicleConfig direct_config(const Scenario& s, std::size_t i, const VehicleFileOptions& o) {
  config::VehicleConfig v;
  v.vehicle_number = static_cast<std::uint8_t>(i + 1);
  v.fleet_size = static_cast<std::uint8_t>(s.vehicles.size());
  if (o.interface.empty() || o.interface.size() > config::kMaxInterfaceName) {
    throw std::runtime_error("CAN interface name \"" + o.interface + "\": expected 1 to " +
                             std::to_string(config::kMaxInterfaceName) + " characters");
  }
  std::memcpy(v.can.interface, o.interface.c_str(), o.interface.size() + 1);
  v.can.mode = o.frame_mode;
  v.can.bitrate = o.bitrate;
  v.can.data_bitrate = o.data_bitrate;
  v.realtime.priority = o.priority;
  v.realtime.cpu = o.cpu;
  v.realtime.lock_memory = o.lock_memory;
  v.app = vehicle_app_config(s, i);
  v.app.frame_mode = o.frame_mode;
  return v;
}

// Every field of the file except [formation] (which the reader resolves into this vehicle's
// offset and neighbours): written from a VehicleConfig, so that the text of what was read back
// equals the text written exactly when every value survived.
std::string body(const config::VehicleConfig& v) {
  const AppConfig& a = v.app;
  const ControllerConfig& c = a.controller;
  std::string t;
  auto line = [&t](const std::string& key, const std::string& value) {
    t += key + " = " + value + "\n";
  };
  t += "[vehicle]\n";
  line("number", std::to_string(v.vehicle_number));
  line("scheme", quoted(scheme_name(c.scheme)));
  line("autostart", a.autostart ? "true" : "false");
  t += "\n[can]\n";
  line("interface", quoted(v.can.interface));
  const bool fd = v.can.mode == can::FrameMode::kFd;
  line("mode", quoted(fd ? "fd" : "classic"));
  line("bitrate", std::to_string(v.can.bitrate));
  if (fd) line("data_bitrate", std::to_string(v.can.data_bitrate));
  t += "\n[realtime]\n";
  line("priority", std::to_string(v.realtime.priority));
  line("cpu", std::to_string(v.realtime.cpu));
  line("lock_memory", v.realtime.lock_memory ? "true" : "false");
  t += "\n[timing]\n";
  line("control_period", seconds(c.control_period, "timing.control_period"));
  line("nav_period", seconds(c.nav_period, "timing.nav_period"));
  line("horizon", std::to_string(c.horizon));
  line("nav_timeout", seconds(a.nav_timeout, "timing.nav_timeout"));
  line("neighbour_timeout", seconds(a.neighbour_timeout, "timing.neighbour_timeout"));
  line("recovery_hold", seconds(a.recovery_hold, "timing.recovery_hold"));
  if (c.reference.kind == PathKind::kHelix) {
    const HelixParams& h = c.reference.helix;
    t += "\n[reference]\n";
    line("radius", exact(static_cast<double>(h.radius), "reference.radius"));
    line("angular_rate", exact(static_cast<double>(h.angular_rate), "reference.angular_rate"));
    line("climb_rate", exact(static_cast<double>(h.climb_rate), "reference.climb_rate"));
    line("centre", "[" + exact(static_cast<double>(h.x_centre), "reference.centre") + ", " +
                       exact(static_cast<double>(h.y_centre), "reference.centre") + "]");
    line("z0", exact(static_cast<double>(h.z0), "reference.z0"));
  }
  t += "\n[model]\n";
  line("mass", vec5(c.nominal.mass, "model.mass"));
  line("linear_damping", vec5(c.nominal.linear_damping, "model.linear_damping"));
  line("quadratic_damping", vec5(c.nominal.quadratic_damping, "model.quadratic_damping"));
  line("rigid_mass", exact(static_cast<double>(c.nominal.rigid_mass), "model.rigid_mass"));
  line("z_g", exact(static_cast<double>(c.nominal.z_g), "model.z_g"));
  line("z_b", exact(static_cast<double>(c.nominal.z_b), "model.z_b"));
  t += "\n[limits]\n";
  line("velocity", vec5(c.limits.nu_max, "limits.velocity"));
  line("force", vec5(c.limits.tau_max, "limits.force"));
  line("z_min", exact(static_cast<double>(c.limits.z_min), "limits.z_min"));
  line("z_max", exact(static_cast<double>(c.limits.z_max), "limits.z_max"));
  line("theta_max", exact(static_cast<double>(c.limits.theta_max), "limits.theta_max"));
  t += "\n[gains]\n";
  line("Kp", vec5(c.gains.kp, "gains.Kp"));
  line("Kv", vec5(c.gains.kv, "gains.Kv"));
  line("Lambda1", vec5(c.gains.lambda1, "gains.Lambda1"));
  line("Lambda2", vec5(c.gains.lambda2, "gains.Lambda2"));
  line("Q1", vec5(c.weights.q1, "gains.Q1"));
  line("Qij", vec5(c.weights.qij, "gains.Qij"));
  line("Q2", vec5(c.weights.q2, "gains.Q2"));
  line("R1", vec5(c.weights.r1, "gains.R1"));
  line("R2", vec5(c.weights.r2, "gains.R2"));
  t += "\n[observer]\n";
  line("kind", quoted(observer_kind_name(c.observer_kind)));
  line("alpha1", exact(static_cast<double>(c.observer.alpha1), "observer.alpha1"));
  line("beta1", exact(static_cast<double>(c.observer.beta1), "observer.beta1"));
  line("beta2", exact(static_cast<double>(c.observer.beta2), "observer.beta2"));
  line("beta3", exact(static_cast<double>(c.observer.beta3), "observer.beta3"));
  line("leso_bandwidth", exact(static_cast<double>(c.leso_bandwidth), "observer.leso_bandwidth"));
  t += "\n[mpc]\n";
  line("max_sqp_iterations", std::to_string(c.mpc.position.max_sqp_iterations));
  line("max_qp_iterations", std::to_string(c.mpc.position.max_qp_iterations));
  line("state_penalty",
       exact(static_cast<double>(c.mpc.position.state_penalty), "mpc.state_penalty"));
  line("input_cost", quoted(c.mpc.literal_input_cost ? "literal" : "offset_free"));
  line("model_uncertainty",
       exact(static_cast<double>(c.mpc.model_uncertainty), "mpc.model_uncertainty"));
  line("velocity_margin", exact(static_cast<double>(c.mpc.velocity_margin), "mpc.velocity_margin"));
  line("lyapunov_share", exact(static_cast<double>(c.mpc.lyapunov_share), "mpc.lyapunov_share"));
  t += "\n[astasmc]\n";
  line("lambda", vec5(c.astasmc.lambda, "astasmc.lambda"));
  line("mu", vec5(c.astasmc.mu, "astasmc.mu"));
  line("alpha_init", vec5(c.astasmc.alpha_init, "astasmc.alpha_init"));
  line("alpha_min", vec5(c.astasmc.alpha_min, "astasmc.alpha_min"));
  line("alpha_max", vec5(c.astasmc.alpha_max, "astasmc.alpha_max"));
  line("v_max", vec5(c.astasmc.v_max, "astasmc.v_max"));
  line("omega1", exact(static_cast<double>(c.astasmc.omega1), "astasmc.omega1"));
  line("gamma1", exact(static_cast<double>(c.astasmc.gamma1), "astasmc.gamma1"));
  line("epsilon", exact(static_cast<double>(c.astasmc.epsilon), "astasmc.epsilon"));
  line("leader_gain", exact(static_cast<double>(c.astasmc.leader_gain), "astasmc.leader_gain"));
  t += "\n[conventional_dlmpc]\n";
  line("lambda", vec5(c.conventional.lambda, "conventional_dlmpc.lambda"));
  line("kp", vec5(c.conventional.kp, "conventional_dlmpc.kp"));
  line("kd", vec5(c.conventional.kd, "conventional_dlmpc.kd"));
  line("observer", quoted(observer_kind_name(c.conventional.observer_kind)));
  return t;
}

// [path]: the scenario's route as the mission computer describes it (waypoints, turn shape,
// time law, depth knots); the vehicle compiles it as the simulator did.
std::string path(const Scenario& s) {
  if (!s.mission.has_path) return "";
  const RouteSpec& r = s.mission.route;
  std::string t = "\n[path]\n";
  auto rows = [](const std::array<real_t, kMaxWaypoints>& a,
                 const std::array<real_t, kMaxWaypoints>& b, std::size_t n, const char* field) {
    std::string v = "[";
    for (std::size_t k = 0; k < n; ++k) {
      v += "[" + exact(static_cast<double>(a[k]), field) + ", " +
           exact(static_cast<double>(b[k]), field) + "]";
      v += k + 1 < n ? ", " : "]";
    }
    return v;
  };
  std::array<real_t, kMaxWaypoints> ds{}, dz{};
  for (std::size_t k = 0; k < r.depth.count; ++k) {
    ds[k] = r.depth.s[k];
    dz[k] = r.depth.z[k];
  }
  t += "waypoints = " + rows(r.x, r.y, r.count, "path.waypoints") + "\n";
  t += "turn_radius = " + exact(static_cast<double>(r.turn_radius), "path.turn_radius") + "\n";
  t += "ramp_length = " + exact(static_cast<double>(r.ramp_length), "path.ramp_length") + "\n";
  t += "cruise_speed = " + exact(static_cast<double>(r.law.cruise_speed), "path.cruise_speed") +
       "\n";
  t += "start_speed = " + exact(static_cast<double>(r.law.start_speed), "path.start_speed") + "\n";
  t += "ramp_time = " + exact(static_cast<double>(r.law.ramp_time), "path.ramp_time") + "\n";
  t += "depth = " + rows(ds, dz, r.depth.count, "path.depth") + "\n";
  return t;
}

bool same_route(const RoutePath& a, const RoutePath& b) {
  if (a.count != b.count || a.length != b.length || a.law.cruise_speed != b.law.cruise_speed ||
      a.law.start_speed != b.law.start_speed || a.law.ramp_time != b.law.ramp_time ||
      a.depth.count != b.depth.count) {
    return false;
  }
  for (std::size_t k = 0; k < a.count; ++k) {
    const PathSegment& p = a.segment[k];
    const PathSegment& q = b.segment[k];
    if (p.s0 != q.s0 || p.length != q.length || p.x0 != q.x0 || p.y0 != q.y0 || p.psi0 != q.psi0 ||
        p.k0 != q.k0 || p.k1 != q.k1) {
      return false;
    }
  }
  for (std::size_t k = 0; k < a.depth.count; ++k) {
    if (a.depth.s[k] != b.depth.s[k] || a.depth.z[k] != b.depth.z[k]) return false;
  }
  return true;
}

std::string formation(const Scenario& s) {
  std::string t = "\n[formation]\noffsets = [\n";
  for (const VehicleSpec& v : s.vehicles) {
    t += "  [";
    for (int k = 0; k < 5; ++k) {
      t += exact(v.offset[k], "formation.offsets");
      t += k < 4 ? ", " : "],\n";
    }
  }
  t += "]\nadjacency = [\n";
  for (const std::vector<double>& row : s.adjacency) {
    t += "  [";
    for (std::size_t j = 0; j < row.size(); ++j) {
      t += exact(row[j], "formation.adjacency");
      t += j + 1 < row.size() ? ", " : "],\n";
    }
  }
  t += "]\n";
  return t;
}

bool same_neighbours(const NeighbourSet& a, const NeighbourSet& b) {
  if (a.count != b.count) return false;
  for (std::size_t k = 0; k < a.count; ++k) {
    if (a.index[k] != b.index[k] || a.weight[k] != b.weight[k] || a.relative[k] != b.relative[k]) {
      return false;
    }
  }
  return true;
}

struct Checked {
  std::string text;
  config::VehicleConfig read;
};

Checked make(const Scenario& s, std::size_t i, const VehicleFileOptions& o) {
  if (i >= s.vehicles.size()) throw std::runtime_error("no vehicle " + std::to_string(i + 1));
  const config::VehicleConfig direct = direct_config(s, i, o);
  const SolverSettings& p = direct.app.controller.mpc.position;
  const SolverSettings& q = direct.app.controller.mpc.velocity;
  if (p.max_sqp_iterations != q.max_sqp_iterations || p.max_qp_iterations != q.max_qp_iterations ||
      p.state_penalty != q.state_penalty) {
    throw std::runtime_error("[mpc]: a vehicle file gives both DLMPC layers the same settings");
  }
  // Formation changes are not part of the file: they reach the firmware with the mission the
  // simulator uploads (MissionUpload, sim_host/runner/mission_upload.hpp), as the route does.
  if (direct.app.controller.reference.kind == PathKind::kRoute && !s.mission.has_path) {
    throw std::runtime_error("the scenario's route has no [path] description to write");
  }
  Checked c;
  c.text = "# vehicle " + std::to_string(i + 1) + " of scenario '" + s.name +
           "' (written by the simulator; format: /etc/auv-fw/vehicle.toml)\n" + body(direct) +
           path(s) + formation(s);
  const std::string name = "vehicle" + std::to_string(i + 1) + ".toml";
  config::ConfigError error;
  if (!config::read_vehicle_config(c.text.data(), c.text.size(), name.c_str(), &c.read, &error)) {
    throw std::runtime_error("the vehicle file written for the scenario is refused: " +
                             std::string(error.message));
  }
  const ControllerConfig& got = c.read.app.controller;
  const ControllerConfig& want = direct.app.controller;
  const bool same_path = got.reference.kind == want.reference.kind &&
                         (want.reference.kind == PathKind::kHelix ||
                          same_route(got.reference.route, want.reference.route));
  if (body(c.read) != body(direct) || !same_path || got.offset != want.offset ||
      got.vehicle_index != want.vehicle_index ||
      !same_neighbours(got.neighbours, want.neighbours)) {
    throw std::runtime_error(name + ": the configuration read back differs from the scenario's");
  }
  return c;
}

}  // namespace

std::string vehicle_file_text(const Scenario& s, std::size_t i, const VehicleFileOptions& o) {
  return make(s, i, o).text;
}

config::VehicleConfig vehicle_file_config(const Scenario& s, std::size_t i,
                                          const VehicleFileOptions& o) {
  return make(s, i, o).read;
}

std::vector<std::string> write_vehicle_files(const Scenario& s, const std::string& dir,
                                             const VehicleFileOptions& o) {
  std::vector<std::string> paths;
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    const std::string path = dir + "/vehicle" + std::to_string(i + 1) + ".toml";
    std::ofstream f(path);
    f << vehicle_file_text(s, i, o);
    f.close();
    if (!f) throw std::runtime_error("cannot write " + path);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace auv::sim
