// Scenario files: the shipped paper scenario reproduces Section 5.1; every kind of bad field
// gives its own message naming the file and the field; a rejected scenario writes nothing.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "firmware/core/config.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scenario_variant.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

std::string read(const std::string& path) {
  return auv::test::slurp(path);
}

// Writes the paper scenario with one textual replacement to a temp file.
std::string variant(const std::string& from, const std::string& to, const std::string& tag) {
  return auv::test::scenario_variant(kPaper, from, to, "scenario_" + tag);
}

std::string error_of(const std::string& path) {
  return auv::test::load_error(path);
}

}  // namespace

TEST_CASE("the shipped paper scenario is Section 5.1 and Table 2") {
  const Scenario s = load_scenario(kPaper);
  REQUIRE(s.vehicles.size() == 4);
  REQUIRE(s.vehicles[0].eta0 == (Vec5d() << 17, 28, -2, 0.08, 2).finished());
  REQUIRE(s.vehicles[1].eta0 == (Vec5d() << 21, 23, -8, 0.06, 2).finished());
  REQUIRE(s.vehicles[2].eta0 == (Vec5d() << 20, 8, -6, -0.05, 2.3).finished());
  REQUIRE(s.vehicles[3].eta0 == (Vec5d() << 30, 17, -3, -0.06, 2.6).finished());
  REQUIRE(s.vehicles[0].offset == (Vec5d() << 0, 0, 8, 0, 0).finished());
  REQUIRE(s.vehicles[1].offset == (Vec5d() << 0, -6, 0, 0, 0).finished());
  REQUIRE(s.vehicles[2].offset == (Vec5d() << 0, 0, -8, 0, 0).finished());
  REQUIRE(s.vehicles[3].offset == (Vec5d() << 0, 6, 0, 0, 0).finished());
  // The paper's d_ij follow from the offsets: d_12 = d_1r - d_2r = [0 6 8 0 0], d_34 = [0 -6 -8].
  REQUIRE(s.vehicles[0].offset - s.vehicles[1].offset == (Vec5d() << 0, 6, 8, 0, 0).finished());
  REQUIRE(s.vehicles[2].offset - s.vehicles[3].offset == (Vec5d() << 0, -6, -8, 0, 0).finished());
  REQUIRE(s.nu_max == (Vec5d() << 2, 1.2, 0.7, 0.1, 0.3).finished());
  REQUIRE(s.tau_max == Vec5d::Constant(500));
  // The controller's own settings land in the firmware's configuration, in its scalar type.
  const ControllerConfig& c = s.controller;
  auto real = [](const Vec5d& v) { return Vec5(v.cast<real_t>()); };
  REQUIRE(c.gains.kp == real((Vec5d() << 5, 5, 5, 1, 1).finished()));
  REQUIRE(c.gains.kv == real((Vec5d() << 3, 3, 3, 1, 1).finished()));
  REQUIRE(c.weights.q1 == real((Vec5d() << 1e3, 1e3, 1e3, 1e2, 1e2).finished()));
  REQUIRE(c.weights.qij == real((Vec5d() << 1e3, 1e3, 1e3, 10, 10).finished()));
  REQUIRE(c.weights.q2 == real((Vec5d() << 1e2, 1e2, 1e2, 10, 10).finished()));
  REQUIRE(c.weights.r1 == real(Vec5d::Constant(1e-2)));
  REQUIRE(c.weights.r2 == real(Vec5d::Constant(1e-1)));
  // No [hierarchical_dlmpc] table: scheme (a) runs with the firmware's own weights.
  const MpcWeights fw = hierarchical_dlmpc_weights();
  REQUIRE(s.hierarchical_weights.r1 == fw.r1);
  REQUIRE(s.hierarchical_weights.q1 == fw.q1);
  REQUIRE(s.hierarchical_weights.q1 != c.weights.q1);
  REQUIRE(c.observer.alpha1 == static_cast<real_t>(0.75));
  REQUIRE(c.observer.beta1 == static_cast<real_t>(0.8));
  REQUIRE(c.observer.beta2 == static_cast<real_t>(0.7));
  REQUIRE(c.observer.beta3 == static_cast<real_t>(0.2));
  REQUIRE(s.control_period == 0.1);
  REQUIRE(controller_config(s, 0).horizon == kDefaultHorizon);
  REQUIRE(s.mass_scale == Vec5d::Constant(0.85));
  REQUIRE(s.helix_rate == Approx(M_PI / 200));
  REQUIRE(s.disturbance.bias == (Vec5d() << 0.2, 0.1, 0.05, 0.2, 0.3).finished());
  REQUIRE(s.disturbance.angular_rate ==
          (Vec5d() << 1.0 / 10, 1.0 / 20, 1.0 / 5, 1.0 / 10, 1.0 / 10).finished());
  REQUIRE(s.duration == 300);
}

TEST_CASE("each kind of bad field gives its own clear message") {
  struct Case {
    const char* tag;
    const char* from;
    const char* to;
    const char* expect;  // substring of the message
  };
  const Case cases[] = {
      {"missing", "duration = 300.0", "", "field 'scenario.duration': missing (required)"},
      {"type", "duration = 300.0", "duration = \"long\"",
       "field 'scenario.duration': expected a number, got a string"},
      {"range", "duration = 300.0", "duration = -5.0",
       "field 'scenario.duration': expected a positive number, got -5"},
      {"length", "velocity = [2.0, 1.2, 0.7, 0.1, 0.3]", "velocity = [2.0, 1.2, 0.7]",
       "field 'limits.velocity': expected an array of 5 numbers, got 3 elements"},
      {"element", "Kp = [5.0, 5.0, 5.0, 1.0, 1.0]", "Kp = [5.0, 5.0, 0.0, 1.0, 1.0]",
       "field 'gains.Kp': element 2: expected > 0, got 0"},
      {"unknown", "horizon = 10", "horizon = 10\nhorizn = 3",
       "field 'timing.horizn': unknown field"},
      {"scheme", "scheme = \"backstepping\"", "scheme = \"pid\"",
       "field 'scenario.scheme': unknown scheme \"pid\"; expected one of: backstepping"},
      {"nesting", "nav_period = 0.02", "nav_period = 0.015",
       "field 'timing.nav_period': expected a whole multiple of timing.plant_step"},
      {"beta3", "beta3 = 0.2", "beta3 = 0.9", "field 'observer.beta3': expected beta3 < 2 alpha1"},
      {"alpha1", "alpha1 = 0.75", "alpha1 = 0.5",
       "field 'observer.alpha1': expected a number in (0.666667, 1)"},
      {"adjacency", "[0, 0, 0, 1],\n  [1, 0, 0, 0],", "[0, 0, 0, 1],",
       "field 'formation.adjacency': expected 4 rows (one per vehicle), got 3"},
      {"selfloop", "[0, 1, 0, 0],\n  [0, 0, 1, 0],", "[0, 1, 1, 0],\n  [0, 0, 1, 0],",
       "field 'formation.adjacency[2]': a vehicle cannot be its own neighbour"},
      {"horizon", "horizon = 10", "horizon = 12",
       "field 'timing.horizon': expected 10 (the MPC horizon is fixed when the firmware is "
       "built"},
      {"pitch", "eta0 = [17.0, 28.0, -2.0, 0.08, 2.0]", "eta0 = [17.0, 28.0, -2.0, 0.9, 2.0]",
       "field 'vehicles[0].eta0': initial pitch must be inside limits.theta_max"},
      {"helix", "period = 400.0", "period = 2.0",
       "field 'reference.period': expected a helix speed 2 pi radius / period in [0.01, 50] m/s, "
       "got 109.956 m/s"},
      {"syntax", "seed = 1", "seed = = 1", "TOML syntax error at line"},
  };
  std::set<std::string> messages;
  for (const Case& c : cases) {
    const std::string path = variant(c.from, c.to, c.tag);
    const std::string msg = error_of(path);
    INFO(c.tag << ": " << msg);
    REQUIRE(msg.find(path) == 0);  // names the file first
    REQUIRE(msg.find(c.expect) != std::string::npos);
    messages.insert(msg.substr(path.size()));
  }
  REQUIRE(messages.size() == std::size(cases));  // every kind has its own message
}

TEST_CASE("the horizon is the compile-time one for every scheme, any other value is refused") {
  // Before, a runtime horizon silently changed the broadcast length of backstepping and
  // ASTASMC while the DLMPCs refused it; now the file may only restate kDefaultHorizon.
  const std::string n = std::to_string(kDefaultHorizon);
  for (const char* scheme :
       {"backstepping", "hierarchical_dlmpc", "conventional_dlmpc", "astasmc"}) {
    INFO(scheme);
    const std::string named = std::string("scheme = \"") + scheme + "\"";
    const std::string base = variant("scheme = \"backstepping\"", named, "scheme_ok");
    REQUIRE(controller_config(load_scenario(base), 0).horizon == kDefaultHorizon);
    for (int other : {1, static_cast<int>(kDefaultHorizon) - 1,
                      static_cast<int>(kDefaultHorizon) + 1, static_cast<int>(kMaxHorizon)}) {
      std::string text = read(base);
      const std::string from = "horizon = " + n;
      const std::size_t at = text.find(from);
      REQUIRE(at != std::string::npos);
      text.replace(at, from.size(), "horizon = " + std::to_string(other));
      const fs::path p = auv::test::scratch_file("scenario_horizon_other.toml");
      std::ofstream(p) << text;
      const std::string msg = error_of(p.string());
      INFO(msg);
      REQUIRE(msg.find("field 'timing.horizon': expected " + n) != std::string::npos);
      REQUIRE(msg.find("got " + std::to_string(other)) != std::string::npos);
    }
  }
  // Omitted, it is the compile-time value.
  const Scenario s = load_scenario(variant("horizon = " + n, "", "no_horizon"));
  REQUIRE(controller_config(s, 0).horizon == kDefaultHorizon);
}

TEST_CASE("any fleet size from 1 to the compile-time maximum loads") {
  std::string base = read(kPaper);
  const auto cut = base.find("[formation]");
  REQUIRE(cut != std::string::npos);
  base = base.substr(0, cut);
  for (std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{7}, auv::kMaxVehicles}) {
    std::ostringstream t;
    t << base << "[formation]\nadjacency = [\n";
    for (std::size_t i = 0; i < n; ++i) {
      t << "  [";
      for (std::size_t j = 0; j < n; ++j)
        t << (j ? ", " : "") << ((n > 1 && j == (i + n - 1) % n) ? 1 : 0);
      t << "],\n";
    }
    t << "]\n";
    for (std::size_t i = 0; i < n; ++i) {
      t << "[[vehicles]]\neta0 = [" << 3.0 * i << ", 0.0, -5.0, 0.0, 0.0]\noffset = [0.0, "
        << 4.0 * i << ", 0.0, 0.0, 0.0]\n";
    }
    const fs::path p = auv::test::scratch_file("scenario_n" + std::to_string(n) + ".toml");
    std::ofstream(p) << t.str();
    const Scenario s = load_scenario(p.string());
    REQUIRE(s.vehicles.size() == n);
  }
  // One more than the maximum is refused with the limit in the message.
  std::ostringstream t;
  const std::size_t n = auv::kMaxVehicles + 1;
  t << base << "[formation]\nadjacency = [\n";
  for (std::size_t i = 0; i < n; ++i) {
    t << "  [";
    for (std::size_t j = 0; j < n; ++j) t << (j ? ", " : "") << 0;
    t << "],\n";
  }
  t << "]\n";
  for (std::size_t i = 0; i < n; ++i) {
    t << "[[vehicles]]\neta0 = [0.0, 0.0, -5.0, 0.0, 0.0]\noffset = [0.0, 0.0, 0.0, 0.0, 0.0]\n";
  }
  const fs::path p = auv::test::scratch_file("scenario_too_many.toml");
  std::ofstream(p) << t.str();
  REQUIRE(error_of(p.string()).find("expected between 1 and 16 [[vehicles]] entries, got 17") !=
          std::string::npos);
}

TEST_CASE("auv_sil writes nothing for a rejected scenario") {
  const std::string path = variant("duration = 300.0", "duration = \"x\"", "cli");
  const fs::path out = auv::test::scratch_file("rejected_out");
  fs::remove_all(out);
  const std::string cmd = std::string(AUV_SIL_EXE) + " -q -s " + path + " -o " + out.string() +
                          " 2> " + auv::test::scratch_file("rejected.err").string();
  const int rc = std::system(cmd.c_str());
  REQUIRE(rc != 0);
  REQUIRE_FALSE(fs::exists(out));
  const std::string err = read(auv::test::scratch_file("rejected.err").string());
  REQUIRE(err.find("field 'scenario.duration'") != std::string::npos);
}
