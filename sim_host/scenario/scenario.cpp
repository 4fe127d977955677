#include "sim_host/scenario/scenario.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <set>
#include <sstream>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/controller_config.hpp"
#include "firmware/control/scheme.hpp"
#include "firmware/core/config.hpp"
#include "firmware/observer/observer_kind.hpp"
#include "firmware/reference/helix.hpp"
#include "sim_host/scenario/faults_table.hpp"
#include "sim_host/scenario/table_reader.hpp"

namespace auv::sim {
namespace {

void read_vehicle_model(TableReader r, Scenario* s) {
  const std::string set = r.string("set");
  if (set != "A")
    r.fail("set", "expected \"A\" (the only built-in parameter set), got \"" + set + "\"");
  s->mass << 215, 265, 265, 80, 80;
  s->linear_damping << 70, 100, 100, 50, 50;
  s->quadratic_damping << 100, 200, 200, 100, 100;
  s->rigid_mass = 185.0;
  s->z_g = 0.01;
  s->z_b = -0.01;
  if (r.has("mass")) s->mass = r.positive_vec5("mass");
  if (r.has("linear_damping")) s->linear_damping = r.nonneg_vec5("linear_damping");
  if (r.has("quadratic_damping")) s->quadratic_damping = r.nonneg_vec5("quadratic_damping");
  if (r.has("rigid_mass")) s->rigid_mass = r.positive("rigid_mass");
  if (r.has("z_g")) s->z_g = r.number("z_g");
  if (r.has("z_b")) s->z_b = r.number("z_b");
  r.finish();
}

// Optional [current]: every key optional, defaults = no current.
void read_current(TableReader r, CurrentSpec* c) {
  auto vec3 = [&](const std::string& key) {
    const std::vector<double> v = r.numbers(key, 3);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  if (r.has("mean")) c->mean = vec3("mean");
  if (r.has("amplitude")) c->amplitude = vec3("amplitude");
  if (r.has("period")) c->period = r.positive("period");
  if (r.has("phase")) c->phase = r.number("phase");
  r.finish();
}

Vec5 to_real(const Vec5d& v) {
  return v.cast<real_t>();
}

// Optional [astasmc]: every key optional, defaults = the firmware's tuned gains.
void read_astasmc(TableReader r, AstasmcGains* a) {
  auto vec = [&](const std::string& key, Vec5* out) {
    if (r.has(key)) *out = to_real(r.positive_vec5(key));
  };
  auto scalar = [&](const std::string& key, real_t* out) {
    if (r.has(key)) *out = static_cast<real_t>(r.positive(key));
  };
  vec("lambda", &a->lambda);
  vec("mu", &a->mu);
  vec("alpha_init", &a->alpha_init);
  vec("alpha_min", &a->alpha_min);
  vec("alpha_max", &a->alpha_max);
  vec("v_max", &a->v_max);
  scalar("omega1", &a->omega1);
  scalar("gamma1", &a->gamma1);
  scalar("epsilon", &a->epsilon);
  scalar("leader_gain", &a->leader_gain);
  for (int k = 0; k < 5; ++k) {
    if (a->alpha_min[k] > a->alpha_init[k] || a->alpha_init[k] > a->alpha_max[k]) {
      r.fail("alpha_init",
             "expected alpha_min <= alpha_init <= alpha_max in element " + std::to_string(k));
    }
  }
  r.finish();
}

ObserverKind read_observer_kind(TableReader& r, const std::string& key) {
  const std::string name = r.string(key);
  ObserverKind kind;
  if (!parse_observer_kind(name.c_str(), &kind)) {
    r.fail(key, "unknown observer \"" + name +
                    "\"; expected one of: " + std::string(kObserverKindNames));
  }
  return kind;
}

// Optional [conventional_dlmpc]: every key optional, defaults = the firmware's gains.
void read_conventional(TableReader r, ConventionalDlmpcSettings* c) {
  if (r.has("lambda")) c->lambda = to_real(r.positive_vec5("lambda"));
  if (r.has("kp")) c->kp = to_real(r.positive_vec5("kp"));
  if (r.has("kd")) c->kd = to_real(r.positive_vec5("kd"));
  if (r.has("observer")) c->observer_kind = read_observer_kind(r, "observer");
  r.finish();
}

}  // namespace

void validate_scenario(const Scenario& s) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw ScenarioError(s.file + ": field '" + field + "': " + what);
  };
  // The control and navigation periods must be whole multiples of the plant step.
  auto multiple = [](double big, double small) {
    const double k = big / small;
    return std::fabs(k - std::round(k)) < 1e-9 * k && std::round(k) >= 1;
  };
  if (!multiple(s.nav_period, s.plant_step)) {
    fail("timing.nav_period", "expected a whole multiple of timing.plant_step (" +
                                  TableReader::fmt(s.plant_step) + " s), got " +
                                  TableReader::fmt(s.nav_period));
  }
  if (!multiple(s.control_period, s.nav_period)) {
    fail("timing.control_period", "expected a whole multiple of timing.nav_period (" +
                                      TableReader::fmt(s.nav_period) + " s), got " +
                                      TableReader::fmt(s.control_period));
  }
  if (s.vehicles.empty() || s.vehicles.size() > kMaxVehicles) {
    fail("vehicles", "expected between 1 and " + std::to_string(kMaxVehicles) +
                         " [[vehicles]] entries, got " + std::to_string(s.vehicles.size()));
  }
  const std::size_t n = s.vehicles.size();
  if (s.adjacency.size() != n) {
    fail("formation.adjacency", "expected " + std::to_string(n) + " rows (one per vehicle), got " +
                                    std::to_string(s.adjacency.size()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::string row = "formation.adjacency[" + std::to_string(i) + "]";
    if (s.adjacency[i].size() != n) {
      fail(row, "expected " + std::to_string(n) + " weights, got " +
                    std::to_string(s.adjacency[i].size()));
    }
    std::size_t degree = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const double a = s.adjacency[i][j];
      if (!std::isfinite(a) || !(a >= 0)) {
        fail(row, "expected finite weights >= 0, got " + TableReader::fmt(a));
      }
      if (i == j && a != 0) fail(row, "a vehicle cannot be its own neighbour (diagonal must be 0)");
      if (a > 0) ++degree;
    }
    if (degree > kMaxNeighbours) {
      fail(row, "at most " + std::to_string(kMaxNeighbours) + " neighbours per vehicle, got " +
                    std::to_string(degree));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (std::fabs(s.vehicles[i].eta0[3]) >= s.theta_max) {
      fail("vehicles[" + std::to_string(i) + "].eta0",
           "initial pitch must be inside limits.theta_max (" + TableReader::fmt(s.theta_max) + ")");
    }
  }
  Scheme scheme;
  if (!parse_scheme(s.scheme.c_str(), &scheme)) {
    fail("scenario.scheme",
         "unknown scheme \"" + s.scheme + "\"; expected one of: " + std::string(kSchemeNames));
  }
}

Scenario load_scenario(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << path << ": TOML syntax error at line " << e.source().begin.line << ", column "
      << e.source().begin.column << ": " << e.description();
    throw ScenarioError(o.str());
  }

  Scenario s;
  s.file = path;
  TableReader r(path, root, "");
  {
    TableReader t = r.sub("scenario");
    s.name = t.string("name");
    s.scheme = t.string("scheme");
    s.duration = t.positive("duration");
    s.seed = static_cast<std::uint64_t>(t.integer("seed", 0, INT64_MAX));
    t.finish();
  }
  {
    TableReader t = r.sub("timing");
    s.control_period = t.positive("control_period");
    s.nav_period = t.positive("nav_period");
    s.plant_step = t.in_range("plant_step", 0.0, 0.01);  // >= 100 Hz
    if (!(s.plant_step > 0)) t.fail("plant_step", "expected a number in (0, 0.01], got 0");
    if (t.has("horizon")) {
      const int64_t h = t.integer("horizon", INT64_MIN, INT64_MAX);
      if (h != static_cast<int64_t>(kDefaultHorizon)) {
        t.fail("horizon", "expected " + std::to_string(kDefaultHorizon) +
                              " (the MPC horizon is fixed when the firmware is built: "
                              "kDefaultHorizon in firmware/core/config.hpp), got " +
                              std::to_string(h));
      }
    }
    t.finish();
  }
  if (!r.has("path") || r.has("reference")) {  // [path] replaces the helix
    TableReader t = r.sub("reference");
    s.helix_radius = t.positive("radius");
    s.helix_rate = 2.0 * M_PI / t.positive("period");
    s.helix_climb = t.number("climb_rate");
    const std::vector<double> c = t.numbers("centre", 2);
    s.helix_x = c[0];
    s.helix_y = c[1];
    s.helix_z0 = t.number("z0");
    // The controller refuses a helix outside the speed range it supports (helix.hpp).
    const double speed = s.helix_radius * s.helix_rate;
    const double lo = static_cast<double>(kHelixMinHorizontalSpeed);
    const double hi = static_cast<double>(kHelixMaxSpeed);
    if (!(speed >= lo && speed <= hi)) {
      t.fail("period", "expected a helix speed 2 pi radius / period in [" + TableReader::fmt(lo) +
                           ", " + TableReader::fmt(hi) + "] m/s, got " + TableReader::fmt(speed) +
                           " m/s");
    }
    if (!(std::fabs(s.helix_climb) <= hi)) {
      t.fail("climb_rate", "expected |climb_rate| <= " + TableReader::fmt(hi) + " m/s, got " +
                               TableReader::fmt(s.helix_climb) + " m/s");
    }
    t.finish();
  }
  read_vehicle_model(r.sub("vehicle"), &s);
  {
    TableReader t = r.sub("plant");
    s.mass_scale = t.scale5("mass_scale", 0.85);
    s.linear_scale = t.scale5("linear_damping_scale", 0.85);
    s.quadratic_scale = t.scale5("quadratic_damping_scale", 0.85);
    s.random_uncertainty =
        t.has("random_uncertainty") ? t.in_range("random_uncertainty", 0.0, 0.5) : 0.0;
    s.restoring_moment = t.boolean("restoring_moment");
    t.finish();
  }
  {
    TableReader t = r.sub("disturbance");
    s.disturbance.bias = t.nonneg_vec5("bias");
    s.disturbance.amplitude = t.nonneg_vec5("amplitude");
    s.disturbance.angular_rate = t.nonneg_vec5("angular_rate");
    t.finish();
  }
  if (r.has("current")) read_current(r.sub("current"), &s.current);
  {
    TableReader t = r.sub("navigation");
    s.eta_noise = t.nonneg_vec5("eta_noise");
    s.nu_noise = t.nonneg_vec5("nu_noise");
    t.finish();
  }
  {
    TableReader t = r.sub("limits");
    s.nu_max = t.positive_vec5("velocity");
    s.tau_max = t.positive_vec5("force");
    s.z_min = t.number("z_min");
    s.z_max = t.number("z_max");
    if (!(s.z_min < s.z_max)) t.fail("z_max", "expected z_max > z_min");
    s.theta_max = t.in_range("theta_max", 0.0, 1.5, true);
    t.finish();
  }
  ControllerConfig& c = s.controller;
  {
    TableReader t = r.sub("gains");
    c.weights.q1 = to_real(t.positive_vec5("Q1"));
    c.weights.qij = to_real(t.positive_vec5("Qij"));
    c.weights.q2 = to_real(t.positive_vec5("Q2"));
    c.weights.r1 = to_real(t.positive_vec5("R1"));
    c.weights.r2 = to_real(t.positive_vec5("R2"));
    c.gains.kp = to_real(t.positive_vec5("Kp"));
    c.gains.kv = to_real(t.positive_vec5("Kv"));
    c.gains.lambda1 = to_real(t.positive_vec5("Lambda1"));
    c.gains.lambda2 = to_real(t.positive_vec5("Lambda2"));
    t.finish();
  }
  {
    TableReader t = r.sub("observer");
    const double alpha1 = t.in_range("alpha1", 2.0 / 3.0, 1.0, true);
    const double beta1 = t.positive("beta1");
    const double beta2 = t.positive("beta2");
    const double beta3 = t.positive("beta3");
    if (!(beta3 < 2.0 * alpha1 * beta1 * beta2)) {
      t.fail("beta3", "expected beta3 < 2 alpha1 beta1 beta2 = " +
                          TableReader::fmt(2.0 * alpha1 * beta1 * beta2) + " (Appendix A), got " +
                          TableReader::fmt(beta3));
    }
    c.observer.alpha1 = static_cast<real_t>(alpha1);
    c.observer.beta1 = static_cast<real_t>(beta1);
    c.observer.beta2 = static_cast<real_t>(beta2);
    c.observer.beta3 = static_cast<real_t>(beta3);
    if (t.has("kind")) c.observer_kind = read_observer_kind(t, "kind");
    if (t.has("leso_bandwidth")) {
      c.leso_bandwidth = static_cast<real_t>(t.positive("leso_bandwidth"));
    }
    t.finish();
  }
  if (r.has("astasmc")) read_astasmc(r.sub("astasmc"), &c.astasmc);
  if (r.has("conventional_dlmpc")) read_conventional(r.sub("conventional_dlmpc"), &c.conventional);
  s.hierarchical_weights = hierarchical_dlmpc_weights();  // the firmware's defaults for (a)
  if (r.has("hierarchical_dlmpc")) {
    TableReader t = r.sub("hierarchical_dlmpc");
    MpcWeights& w = s.hierarchical_weights;
    if (t.has("Q1")) w.q1 = to_real(t.positive_vec5("Q1"));
    if (t.has("Qij")) w.qij = to_real(t.positive_vec5("Qij"));
    if (t.has("Q2")) w.q2 = to_real(t.positive_vec5("Q2"));
    if (t.has("R1")) w.r1 = to_real(t.positive_vec5("R1"));
    if (t.has("R2")) w.r2 = to_real(t.positive_vec5("R2"));
    if (t.has("model_uncertainty")) {
      c.mpc.model_uncertainty = static_cast<real_t>(t.in_range("model_uncertainty", 0.0, 10.0));
    }
    if (t.has("velocity_margin")) {
      c.mpc.velocity_margin = static_cast<real_t>(t.in_range("velocity_margin", 0.0, 0.5));
    }
    if (t.has("lyapunov_share")) {
      c.mpc.lyapunov_share = static_cast<real_t>(t.in_range("lyapunov_share", 1e-3, 1.0));
    }
    if (t.has("munk_yaw_share")) {
      c.mpc.munk_yaw_share = static_cast<real_t>(t.in_range("munk_yaw_share", 0.0, 10.0));
    }
    if (t.has("munk_pitch_share")) {
      c.mpc.munk_pitch_share = static_cast<real_t>(t.in_range("munk_pitch_share", 0.0, 10.0));
    }
    if (t.has("brake_share")) {
      c.mpc.brake_share = static_cast<real_t>(t.in_range("brake_share", 0.0, 10.0));
    }
    if (t.has("coupling_radius")) {
      c.mpc.coupling_radius = static_cast<real_t>(t.in_range("coupling_radius", 0.0, 1e3));
    }
    if (t.has("pitch_budget_share")) {
      c.mpc.pitch_budget_share = static_cast<real_t>(t.in_range("pitch_budget_share", 0.0, 1.0));
    }
    if (t.has("yaw_budget_share")) {
      c.mpc.yaw_budget_share = static_cast<real_t>(t.in_range("yaw_budget_share", 0.0, 1.0));
    }
    if (t.has("attitude_floor")) {
      c.mpc.attitude_floor = static_cast<real_t>(t.in_range("attitude_floor", 1e-3, 1.5));
    }
    t.finish();
  }
  {
    TableReader t = r.sub("formation");
    const toml::node& n = t.node("adjacency");
    const toml::array* rows = n.as_array();
    if (rows == nullptr)
      t.fail("adjacency", "expected an array of rows, got " + TableReader::type_name(n));
    for (std::size_t i = 0; i < rows->size(); ++i) {
      const toml::array* row = rows->get(i)->as_array();
      if (row == nullptr) t.fail("adjacency", "row " + std::to_string(i) + ": expected an array");
      std::vector<double> w;
      for (std::size_t j = 0; j < row->size(); ++j) {
        const toml::node& e = *row->get(j);
        if (auto v = e.value_exact<double>()) {
          w.push_back(*v);
        } else if (auto iv = e.value_exact<int64_t>()) {
          w.push_back(static_cast<double>(*iv));
        } else {
          t.fail("adjacency", "row " + std::to_string(i) + ", element " + std::to_string(j) +
                                  ": expected a number, got " + TableReader::type_name(e));
        }
      }
      s.adjacency.push_back(w);
    }
    t.finish();
  }
  if (r.has("mpc")) {
    TableReader t = r.sub("mpc");
    // Both DLMPC layers take the same solver settings.
    for (SolverSettings* m : {&c.mpc.position, &c.mpc.velocity}) {
      if (t.has("max_sqp_iterations")) {
        m->max_sqp_iterations =
            static_cast<std::uint16_t>(t.integer("max_sqp_iterations", 1, 1000));
      }
      if (t.has("max_qp_iterations")) {
        m->max_qp_iterations = static_cast<std::uint16_t>(t.integer("max_qp_iterations", 1, 10000));
      }
      if (t.has("state_penalty"))
        m->state_penalty = static_cast<real_t>(t.positive("state_penalty"));
    }
    if (t.has("input_cost")) {
      const std::string cost = t.string("input_cost");
      if (cost != "offset_free" && cost != "literal") {
        t.fail("input_cost", "expected \"offset_free\" or \"literal\", got \"" + cost + "\"");
      }
      c.mpc.literal_input_cost = cost == "literal";
    }
    t.finish();
  }
  {
    const toml::node& n = r.node("vehicles");
    const toml::array* a = n.as_array();
    if (a == nullptr || !a->is_array_of_tables()) {
      r.fail("vehicles", "expected [[vehicles]] tables, got " + TableReader::type_name(n));
    }
    for (std::size_t i = 0; i < a->size(); ++i) {
      TableReader v(path, *a->get(i)->as_table(), "vehicles[" + std::to_string(i) + "]");
      VehicleSpec spec;
      spec.eta0 = v.vec5("eta0");
      spec.nu0 = v.has("nu0") ? v.vec5("nu0") : Vec5d::Zero();
      spec.offset = v.vec5("offset");
      v.finish();
      s.vehicles.push_back(spec);
    }
  }
  if (r.has("faults")) s.faults = read_faults(path, r.node("faults"), s.vehicles.size());
  if (r.has("fleet_event")) {
    s.fleet_events = read_fleet_events(path, r.node("fleet_event"), s.vehicles.size(), s.duration,
                                       s.z_min, s.z_max, s.theta_max);
  }
  // The mission tables (sim_host/scenario/mission.cpp), checked against [limits].
  for (const char* key : {"path", "formation_transition", "formation_change"}) {
    if (r.has(key)) (void)r.node(key);
  }
  r.finish();
  validate_scenario(s);
  {
    Limits lim;
    lim.nu_max = to_real(s.nu_max);
    lim.theta_max = static_cast<real_t>(s.theta_max);
    lim.z_min = static_cast<real_t>(s.z_min);
    lim.z_max = static_cast<real_t>(s.z_max);
    std::vector<Vec5d> offsets0;
    for (const VehicleSpec& v : s.vehicles) offsets0.push_back(v.offset);
    read_mission(path, root, path_limits(lim), offset_bounds(lim), offsets0, s.adjacency,
                 &s.mission);
  }
  return s;
}

}  // namespace auv::sim
