// Vehicle configuration files (firmware/config): the TOML subset reader and the vehicle schema.
// Good files give the configuration they say (defaults = the firmware's built-in
// configuration); every bad file is refused with the file, line, field and what was expected,
// and leaves the caller's configuration untouched.
#include <catch2/catch.hpp>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/config/toml_lite.hpp"
#include "firmware/config/vehicle_config.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/reference/path.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;
using namespace auv::config;

namespace {

bool read(const std::string& text, VehicleConfig* out, ConfigError* e) {
  return read_vehicle_config(text.data(), text.size(), "v.toml", out, e);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void require_equal(const Vec5& a, const Vec5& b) {
  for (int k = 0; k < 5; ++k) REQUIRE(a[k] == b[k]);
}

// Every field the controller uses, compared exactly (angular rate: one rounding apart in float).
void require_same_controller(const ControllerConfig& a, const ControllerConfig& b) {
  REQUIRE(a.vehicle_index == b.vehicle_index);
  REQUIRE(a.scheme == b.scheme);
  require_equal(a.nominal.mass, b.nominal.mass);
  require_equal(a.nominal.linear_damping, b.nominal.linear_damping);
  require_equal(a.nominal.quadratic_damping, b.nominal.quadratic_damping);
  REQUIRE(a.nominal.rigid_mass == b.nominal.rigid_mass);
  REQUIRE(a.nominal.z_g == b.nominal.z_g);
  REQUIRE(a.nominal.z_b == b.nominal.z_b);
  REQUIRE(a.reference.helix.radius == b.reference.helix.radius);
  REQUIRE(
      a.reference.helix.angular_rate ==
      Approx(b.reference.helix.angular_rate).epsilon(4 * std::numeric_limits<real_t>::epsilon()));
  REQUIRE(a.reference.helix.climb_rate == b.reference.helix.climb_rate);
  REQUIRE(a.reference.helix.z0 == b.reference.helix.z0);
  require_equal(a.offset, b.offset);
  REQUIRE(a.neighbours.count == b.neighbours.count);
  for (std::size_t k = 0; k < a.neighbours.count; ++k) {
    REQUIRE(a.neighbours.index[k] == b.neighbours.index[k]);
    REQUIRE(a.neighbours.weight[k] == b.neighbours.weight[k]);
    require_equal(a.neighbours.relative[k], b.neighbours.relative[k]);
  }
  require_equal(a.gains.kp, b.gains.kp);
  require_equal(a.gains.kv, b.gains.kv);
  require_equal(a.gains.lambda1, b.gains.lambda1);
  require_equal(a.gains.lambda2, b.gains.lambda2);
  require_equal(a.weights.q1, b.weights.q1);
  require_equal(a.weights.qij, b.weights.qij);
  require_equal(a.weights.q2, b.weights.q2);
  require_equal(a.weights.r1, b.weights.r1);
  require_equal(a.weights.r2, b.weights.r2);
  REQUIRE(a.observer.alpha1 == b.observer.alpha1);
  REQUIRE(a.observer.beta3 == b.observer.beta3);
  REQUIRE(a.observer_kind == b.observer_kind);
  REQUIRE(a.leso_bandwidth == b.leso_bandwidth);
  require_equal(a.limits.nu_max, b.limits.nu_max);
  require_equal(a.limits.tau_max, b.limits.tau_max);
  REQUIRE(a.limits.z_min == b.limits.z_min);
  REQUIRE(a.limits.z_max == b.limits.z_max);
  REQUIRE(a.limits.theta_max == b.limits.theta_max);
  REQUIRE(a.control_period == b.control_period);
  REQUIRE(a.nav_period == b.nav_period);
  REQUIRE(a.horizon == b.horizon);
  require_equal(a.astasmc.lambda, b.astasmc.lambda);
  require_equal(a.astasmc.alpha_max, b.astasmc.alpha_max);
  REQUIRE(a.astasmc.epsilon == b.astasmc.epsilon);
  REQUIRE(a.mpc.position.max_sqp_iterations == b.mpc.position.max_sqp_iterations);
  REQUIRE(a.mpc.velocity.max_qp_iterations == b.mpc.velocity.max_qp_iterations);
  REQUIRE(a.mpc.position.state_penalty == b.mpc.position.state_penalty);
  REQUIRE(a.mpc.literal_input_cost == b.mpc.literal_input_cost);
  REQUIRE(a.mpc.model_uncertainty == b.mpc.model_uncertainty);
  REQUIRE(a.mpc.lyapunov_share == b.mpc.lyapunov_share);
  require_equal(a.conventional.kd, b.conventional.kd);
  REQUIRE(a.conventional.observer_kind == b.conventional.observer_kind);
}

}  // namespace

TEST_CASE("vehicle config: an empty file is the firmware's default configuration") {
  VehicleConfig c;
  ConfigError e;
  REQUIRE(read("", &c, &e));
  ControllerConfig paper;
  REQUIRE(paper_controller_config(0, &paper) == Status::kOk);
  require_same_controller(c.app.controller, paper);
  REQUIRE(c.vehicle_number == 1);
  REQUIRE(c.fleet_size == 4);
  REQUIRE(std::strcmp(c.can.interface, "can0") == 0);
  REQUIRE(c.can.mode == can::FrameMode::kFd);
  REQUIRE(c.can.bitrate == 1000000);
  REQUIRE(c.can.data_bitrate == 5000000);
  REQUIRE(c.realtime.priority == 0);
  REQUIRE(c.realtime.cpu == -1);
  REQUIRE(c.realtime.lock_memory);
  const AppConfig app_defaults{};
  REQUIRE(c.app.nav_timeout == app_defaults.nav_timeout);
  REQUIRE(c.app.neighbour_timeout == app_defaults.neighbour_timeout);
  REQUIRE(c.app.recovery_hold == app_defaults.recovery_hold);
  REQUIRE(c.app.autostart == app_defaults.autostart);
}

TEST_CASE("vehicle config: the shipped vehicle.toml states exactly the defaults, per vehicle") {
  const std::string text = slurp(std::string(AUV_SOURCE_DIR) + "/packaging/vehicle.toml");
  REQUIRE(text.size() > 1000);
  for (std::uint8_t number = 1; number <= 4; ++number) {
    std::string t = text;
    const std::string from = "number = 1 ";
    const std::size_t at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), "number = " + std::to_string(number) + " ");
    VehicleConfig c;
    ConfigError e;
    INFO(e.message);
    REQUIRE(read(t, &c, &e));
    ControllerConfig paper;
    REQUIRE(paper_controller_config(static_cast<std::uint8_t>(number - 1), &paper) == Status::kOk);
    require_same_controller(c.app.controller, paper);
    const VehicleConfig d = default_vehicle_config(number);
    REQUIRE(c.vehicle_number == d.vehicle_number);
    REQUIRE(std::strcmp(c.can.interface, d.can.interface) == 0);
    REQUIRE(c.can.bitrate == d.can.bitrate);
    REQUIRE(c.can.data_bitrate == d.can.data_bitrate);
    REQUIRE(c.realtime.priority == d.realtime.priority);
    REQUIRE(c.realtime.cpu == d.realtime.cpu);
    REQUIRE(c.app.nav_timeout == d.app.nav_timeout);
    REQUIRE(c.app.neighbour_timeout == d.app.neighbour_timeout);
  }
}

TEST_CASE("vehicle config: a custom file sets what it says, without touching the heap") {
  const std::string text =
      "# two vehicles on a classic bus\r\n"
      "[vehicle]\n"
      "number = 2\n"
      "scheme = 'astasmc'   # literal string\n"
      "autostart = false\n"
      "[can]\n"
      "interface = \"can1\"\n"
      "mode = \"classic\"\n"
      "bitrate = 500_000\n"
      "[realtime]\n"
      "priority = 80\n"
      "cpu = 1\n"
      "lock_memory = false\n"
      "[timing]\n"
      "control_period = 0.2\n"
      "nav_period = 0.05\n"
      "horizon = 10\n"
      "nav_timeout = 0.25\n"
      "[formation]\n"
      "offsets = [ [1, 2, 3, 0, 0],   # vehicle 1\n"
      "            [-1, -2.5e0, -3, 0, 0], ]\n"
      "adjacency = [[0, 0.5], [2, 0]]\n"
      "[limits]\n"
      "force = [400, 300, 200, 100, 50.5]\n"
      "[observer]\n"
      "kind = \"leso\"\n"
      "leso_bandwidth = 2.5\n"
      "[mpc]\n"
      "input_cost = \"literal\"\n"
      "max_sqp_iterations = 3\n";
  VehicleConfig c;
  ConfigError e;
  {
    test::NoHeapScope guard;
    REQUIRE(read(text, &c, &e));
  }
  const ControllerConfig& k = c.app.controller;
  REQUIRE(c.vehicle_number == 2);
  REQUIRE(c.fleet_size == 2);
  REQUIRE(k.vehicle_index == 1);
  REQUIRE(k.scheme == Scheme::kAstasmc);
  REQUIRE_FALSE(c.app.autostart);
  REQUIRE(std::strcmp(c.can.interface, "can1") == 0);
  REQUIRE(c.can.mode == can::FrameMode::kClassic);
  REQUIRE(c.app.frame_mode == can::FrameMode::kClassic);
  REQUIRE(c.can.bitrate == 500000);
  REQUIRE(c.realtime.priority == 80);
  REQUIRE(c.realtime.cpu == 1);
  REQUIRE_FALSE(c.realtime.lock_memory);
  REQUIRE(k.control_period == 200000);
  REQUIRE(k.nav_period == 50000);
  REQUIRE(k.horizon == kDefaultHorizon);
  REQUIRE(c.app.nav_timeout == 250000);
  REQUIRE(k.offset[0] == R(-1));
  REQUIRE(k.offset[1] == R(-2.5));
  REQUIRE(k.neighbours.count == 1);
  REQUIRE(k.neighbours.index[0] == 0);
  REQUIRE(k.neighbours.weight[0] == R(2));
  // d_ij = d_ir - d_jr
  REQUIRE(k.neighbours.relative[0][0] == R(-2));
  REQUIRE(k.neighbours.relative[0][1] == R(-4.5));
  REQUIRE(k.neighbours.relative[0][2] == R(-6));
  REQUIRE(k.limits.tau_max[4] == R(50.5));
  REQUIRE(k.observer_kind == ObserverKind::kLeso);
  REQUIRE(k.leso_bandwidth == R(2.5));
  REQUIRE(k.mpc.literal_input_cost);
  REQUIRE(k.mpc.position.max_sqp_iterations == 3);
  REQUIRE(k.mpc.velocity.max_sqp_iterations == 3);
  REQUIRE(validate(k) == Status::kOk);
}

TEST_CASE("vehicle config: decimal numbers are read correctly rounded") {
  struct Case {
    const char* text;
    double value;
  };
  const Case cases[] = {{"0.85", 0.85},       {"1e-2", 1e-2},
                        {"1e3", 1e3},         {"-0.06", -0.06},
                        {"2.5e-5", 2.5e-5},   {"+3.25", 3.25},
                        {"0.1", 0.1},         {"123456.789", 123456.789},
                        {"6.02e22", 6.02e22}, {"1_000.000_1", 1000.0001},
                        {"0.0", 0.0},         {"7", 7.0}};
  for (const Case& k : cases) {
    const std::string text = std::string("x = ") + k.text + "\n";
    struct Got {
      double v = -1;
      bool called = false;
    } got;
    ConfigError e;
    auto handler = [](void* ctx, const char*, const char*, unsigned, const TomlValue& v,
                      ConfigError*) {
      auto* g = static_cast<Got*>(ctx);
      g->v = v.number;
      g->called = true;
      return true;
    };
    INFO(k.text);
    REQUIRE(parse_toml(text.data(), text.size(), "n.toml", handler, nullptr, &got, &e));
    REQUIRE(got.called);
    REQUIRE(got.v == k.value);
  }
}

TEST_CASE("vehicle config: every bad file is refused with file, line, field and expectation") {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"[can]\nbitrate = 5\n",
       "v.toml:2: field 'can.bitrate': expected an integer in [10000, 1000000], got 5"},
      {"[can]\nbitrat = 1000000\n",
       "v.toml:2: field 'can.bitrat': unknown key; expected one of: interface, mode, bitrate, "
       "data_bitrate"},
      {"[cann]\n",
       "v.toml:1: unknown table [cann]; expected one of: vehicle, can, realtime, timing, "
       "reference, path, formation, model, limits, gains, observer, mpc, astasmc, "
       "conventional_dlmpc"},
      {"[vehicle]\nnumber = 5\n",
       "v.toml:2: field 'vehicle.number': expected a vehicle of the formation (1 to 4), got 5"},
      {"[vehicle]\nnumber = 1.5\n",
       "v.toml:2: field 'vehicle.number': expected an integer, got a floating-point number"},
      {"[vehicle]\nscheme = \"fancy_mpc\"\n",
       "v.toml:2: field 'vehicle.scheme': unknown scheme \"fancy_mpc\"; expected one of: "
       "backstepping, hierarchical_dlmpc, conventional_dlmpc, astasmc"},
      {"[vehicle]\nautostart = 1\n",
       "v.toml:2: field 'vehicle.autostart': expected true or false, got an integer"},
      {"[can]\nmode = \"classic\"\ndata_bitrate = 2000000\n",
       "v.toml:3: field 'can.data_bitrate': only with can.mode = \"fd\" (classic CAN has one bit "
       "rate: can.bitrate)"},
      {"[can]\nbitrate = 1000000\ndata_bitrate = 500000\n",
       "v.toml:3: field 'can.data_bitrate': expected at least can.bitrate (1000000), got 500000"},
      {"[can]\nmode = \"fdx\"\n",
       "v.toml:2: field 'can.mode': expected \"fd\" or \"classic\", got \"fdx\""},
      {"[can]\ninterface = \"can0/x\"\n",
       "v.toml:2: field 'can.interface': expected an interface name without '/', ':' or spaces, "
       "got \"can0/x\""},
      {"[can]\ninterface = \"a_very_long_name0\"\n",
       "v.toml:2: field 'can.interface': expected an interface name of 1 to 15 characters, got "
       "\"a_very_long_name0\""},
      {"[can]\nbitrate = 1000000\n\nbitrate = 500000\n",
       "v.toml:4: field 'can.bitrate': given twice (first on line 2)"},
      {"[realtime]\npriority = 100\n",
       "v.toml:2: field 'realtime.priority': expected an integer in [0, 99], got 100"},
      {"[realtime]\ncpu = -2\n",
       "v.toml:2: field 'realtime.cpu': expected an integer in [-1, 1023], got -2"},
      {"[timing]\ncontrol_period = 0.05\nnav_period = 0.02\n",
       "v.toml:2: field 'timing.control_period': expected a whole multiple of timing.nav_period "
       "(0.02 s), got 0.05 s"},
      {"[timing]\nnav_period = 0.0000005\n",
       "v.toml:2: field 'timing.nav_period': expected a whole number of microseconds, got 5e-07 s"},
      {"[timing]\nnav_period = -1\n",
       "v.toml:2: field 'timing.nav_period': expected a duration in (0, 10] s, got -1"},
      {"[timing]\nhorizon = 21\n",
       "v.toml:2: field 'timing.horizon': expected 10 (the MPC horizon is fixed when the firmware "
       "is built), got 21"},
      {"[timing]\nhorizon = 5\n",
       "v.toml:2: field 'timing.horizon': expected 10 (the MPC horizon is fixed when the firmware "
       "is built), got 5"},
      {"[reference]\nperiod = 2\n",
       "v.toml:2: field 'reference': expected a helix speed radius |angular_rate| in [0.01, 50] "
       "m/s and |climb_rate| <= 50 m/s, got 109.956 m/s and 0.06 m/s"},
      {"[observer]\nbeta3 = 5\n",
       "v.toml:2: field 'observer.beta3': expected beta3 < 2 alpha1 beta1 beta2 = 0.84 (Appendix "
       "A), got 5"},
      {"[observer]\nalpha1 = 0.5\n",
       "v.toml:2: field 'observer.alpha1': expected a number in [0.666667, 1), got 0.5"},
      {"[observer]\nkind = \"kalman\"\n",
       "v.toml:2: field 'observer.kind': unknown observer \"kalman\"; expected one of: none, "
       "fftes, "
       "ftes_homogeneous, ftes_third_order, leso"},
      {"[limits]\nvelocity = [1, 2, 3]\n",
       "v.toml:2: field 'limits.velocity': expected an array of 5 numbers, got 3"},
      {"[limits]\nforce = [1, 2, -3, 4, 5]\n",
       "v.toml:2: field 'limits.force': element 2: expected > 0, got -3"},
      {"[limits]\nz_min = 5\nz_max = 1\n",
       "v.toml:3: field 'limits.z_max': expected z_max > z_min (5), got 1"},
      {"[limits]\ntheta_max = 1.5\n",
       "v.toml:2: field 'limits.theta_max': expected a number in [0, 1.5), got 1.5"},
      {"[gains]\nKp = \"fast\"\n",
       "v.toml:2: field 'gains.Kp': expected an array of 5 numbers, got a string"},
      {"[model]\nrigid_mass = nan\n",
       "v.toml:2: field 'model.rigid_mass': expected a finite number, got nan"},
      {"[model]\nset = \"B\"\n",
       "v.toml:2: field 'model.set': expected \"A\" (the only built-in parameter set), got \"B\""},
      {"[model]\nlinear_damping = [1, 1, 1, 1, -inf]\n",
       "v.toml:2: field 'model.linear_damping': element 4: expected a finite number, got -inf"},
      {"[mpc]\ninput_cost = \"paper\"\n",
       "v.toml:2: field 'mpc.input_cost': expected \"offset_free\" or \"literal\", got \"paper\""},
      {"[astasmc]\nalpha_init = [9, 9, 9, 9, 9]\n",
       "v.toml:2: field 'astasmc.alpha_init': expected alpha_min <= alpha_init <= alpha_max in "
       "element 0"},
      {"[formation]\noffsets = [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]\n",
       "v.toml:2: field 'formation.adjacency': missing (required with formation.offsets)"},
      {"[formation]\noffsets = [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]\nadjacency = [[0, 1], [1, 1]]\n",
       "v.toml:3: field 'formation.adjacency': row 1, element 1: expected 0 (no self-loop), got 1"},
      {"[formation]\noffsets = [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]\nadjacency = [[0, 1, 0], [1, "
       "0]]\n",
       "v.toml:3: field 'formation.adjacency': row 0: expected 2 weights (a square matrix), got 3"},
      {"[formation]\noffsets = [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]\nadjacency = [[0, 0, 1], [1, 0, "
       "0], [0, 1, 0]]\n",
       "v.toml:3: field 'formation.adjacency': expected 2 rows (one per vehicle in "
       "formation.offsets), got 3"},
      {"[formation]\noffsets = [[0, 0, 0, 0]]\n",
       "v.toml:2: field 'formation.offsets': row 0: expected 5 numbers, got 4"},
      // TOML syntax and the parts of TOML this reader refuses
      {"number = 1\n", "v.toml:1: key 'number' outside any table (expected it under a [table])"},
      {"[can\n", "v.toml:1: TOML syntax error: expected ']' after the table name"},
      {"[can]\n[can]\n", "v.toml:2: TOML syntax error: table [can] defined twice"},
      {"[[vehicles]]\n",
       "v.toml:1: TOML syntax error: arrays of tables ([[...]]) are not supported"},
      {"[can]\nbitrate 1000000\n",
       "v.toml:2: TOML syntax error: expected '=' after the key 'bitrate'"},
      {"[can]\nbitrate =\n", "v.toml:2: TOML syntax error: expected a value after '='"},
      {"[can]\nbitrate = 0x10\n",
       "v.toml:2: TOML syntax error: hexadecimal, octal and binary integers are not supported"},
      {"[can]\nbitrate = 1__000\n",
       "v.toml:2: TOML syntax error: '_' in a number must stand between two digits"},
      {"[can]\nbitrate = 0100\n", "v.toml:2: TOML syntax error: leading zeros are not allowed"},
      {"[can]\ninterface = \"can0\" x\n",
       "v.toml:2: TOML syntax error: expected the end of the line, got 'x'"},
      {"[can]\ninterface = \"can0\n", "v.toml:2: TOML syntax error: unterminated string"},
      {"[can]\ninterface = \"\"\"can0\"\"\"\n",
       "v.toml:2: TOML syntax error: multi-line strings are not supported"},
      {"[vehicle]\nnumber.x = 1\n",
       "v.toml:2: TOML syntax error: dotted keys are not supported (write [vehicle.number] and "
       "then the key)"},
      {"[vehicle]\n\"number\" = 1\n",
       "v.toml:2: TOML syntax error: quoted keys are not supported (use a bare key: letters, "
       "digits, _ and -)"},
      {"[can]\nx = {a = 1}\n",
       "v.toml:2: TOML syntax error: inline tables ({...}) are not supported"},
      {"[vehicle]\nnumber = 1979-05-27\n",
       "v.toml:2: TOML syntax error: dates and times are not supported"},
      {"[limits]\nforce = [1, 2,\n  3, \"4\", 5]\n",
       "v.toml:3: TOML syntax error: arrays may hold numbers only"},
      {"[limits]\nforce = [1, 2, 3, 4, 5\n", "v.toml:3: TOML syntax error: unterminated array"},
      {"[limits]\nforce = [1 2]\n",
       "v.toml:2: TOML syntax error: expected ',' or ']' in the array"},
      {"[limits]\nforce = [[1], 2]\n",
       "v.toml:2: TOML syntax error: expected '[' (a row of numbers) in an array of arrays"},
      {"[reference]\nperiod = 400\nangular_rate = 0.01\n",
       "v.toml:3: field 'reference.angular_rate': give reference.period or "
       "reference.angular_rate, not both (period on line 2)"},
      {"[reference]\nangular_rate = 0.01\nperiod = 400\n",
       "v.toml:3: field 'reference.period': give reference.period or reference.angular_rate, "
       "not both (angular_rate on line 2)"},
      {"[reference]\nangular_rate = 0\n",
       "v.toml:2: field 'reference.angular_rate': expected a non-zero angular rate (rad/s), got 0"},
      {"[path]\nwaypoints = [[0, 0], [100, 0]]\ncruise_speed = 50\n",
       "v.toml:2: field 'path': route refused (speed above the velocity box)"},
      {"[path]\nwaypoints = [[0, 0], [100, 0], [0, 1]]\ncruise_speed = 1\n",
       "v.toml:2: field 'path': route refused (corner sharper than 170 deg)"},
      {"[path]\nwaypoints = [[0, 0], [100, 0]]\n", "v.toml:2: field 'path.cruise_speed': missing"},
      {"[path]\ncruise_speed = 1\n", "v.toml:2: field 'path.waypoints': missing"},
      {"[path]\nwaypoints = [[0, 0, 1], [100, 0]]\ncruise_speed = 1\n",
       "v.toml:2: field 'path.waypoints': row 0: expected 2 numbers, got 3"},
      {"[reference]\nradius = 20\n[path]\nwaypoints = [[0, 0], [100, 0]]\ncruise_speed = 1\n",
       "v.toml:2: field 'reference': give [reference] (the helix) or [path] (a route), not both "
       "([path] on line 4)"},
  };
  for (const Case& k : cases) {
    INFO(k.text);
    VehicleConfig c = default_vehicle_config(3);
    c.can.bitrate = 123456;  // a marker: a refused file must leave the configuration alone
    ConfigError e;
    REQUIRE_FALSE(read(k.text, &c, &e));
    REQUIRE(std::string(e.message) == k.message);
    REQUIRE(c.can.bitrate == 123456);
    REQUIRE(c.vehicle_number == 3);
  }
}

TEST_CASE("vehicle config: an error is reported without touching the heap") {
  const std::string text = "[can]\nbitrate = 5\n";
  VehicleConfig c;
  ConfigError e;
  {
    test::NoHeapScope guard;
    REQUIRE_FALSE(read(text, &c, &e));
  }
  REQUIRE(e.line == 2);
}

TEST_CASE("vehicle config: the helix rate as angular_rate equals the one from the period") {
  VehicleConfig by_period, by_rate;
  ConfigError e;
  REQUIRE(read("[reference]\nperiod = 400\n", &by_period, &e));
  // 2 pi / 400 in its shortest round-trip decimal form (what the simulator writes).
  REQUIRE(read("[reference]\nangular_rate = 0.015707963267948967\n", &by_rate, &e));
  REQUIRE(by_rate.app.controller.reference.helix.angular_rate ==
          by_period.app.controller.reference.helix.angular_rate);
  REQUIRE(read("[reference]\nangular_rate = -0.02\n", &by_rate, &e));  // the other way round
  REQUIRE(by_rate.app.controller.reference.helix.angular_rate == static_cast<real_t>(-0.02));
}

TEST_CASE("vehicle config: [path] gives a route the leader follows instead of the helix") {
  VehicleConfig c;
  ConfigError e;
  REQUIRE(read("[path]\nwaypoints = [[5, -2], [105, -2]]\ncruise_speed = 1.2\ndepth = [[0, 9]]\n",
               &c, &e));
  const ReferencePath& p = c.app.controller.reference;
  REQUIRE(p.kind == PathKind::kRoute);
  REQUIRE(p.route.law.start_speed == p.route.law.cruise_speed);  // no ramp given
  // A straight leg east at constant speed: x = 5 + 1.2 t, y = -2, z = 9, heading 0.
  const ReferenceSample r = reference_at(p, R(10));
  REQUIRE(r.eta[0] == Approx(17.0).margin(1e-4));
  REQUIRE(r.eta[1] == Approx(-2.0).margin(1e-4));
  REQUIRE(r.eta[2] == Approx(9.0).margin(1e-4));
  REQUIRE(r.eta[4] == Approx(0.0).margin(1e-5));
  REQUIRE(r.eta_dot[0] == Approx(1.2).margin(1e-5));
}

TEST_CASE("vehicle config: the ip link command for the configured bit timing") {
  char buf[128];
  CanSettings fd;
  REQUIRE(can_link_command(fd, buf, sizeof buf));
  REQUIRE(std::string(buf) ==
          "ip link set can0 up type can bitrate 1000000 dbitrate 5000000 fd on");
  CanSettings classic;
  std::strcpy(classic.interface, "can1");
  classic.mode = can::FrameMode::kClassic;
  classic.bitrate = 500000;
  REQUIRE(can_link_command(classic, buf, sizeof buf));
  REQUIRE(std::string(buf) == "ip link set can1 up type can bitrate 500000");
  REQUIRE_FALSE(can_link_command(classic, buf, 10));
}
