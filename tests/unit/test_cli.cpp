// The command line of auv_sil refuses bad input before it writes anything: overrides that are
// not numbers, out of range or non-finite, a scenario path that is missing or a folder, a
// scenario name that is not a plain folder name, a run too long to hold in memory, a malformed
// command line. Each ends with exit 2, a message naming the flag or the file and field and
// what was expected, and no file written.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "sim_host/compare/compare.hpp"
#include "sim_host/compare/input_checks.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = auv::test::scenario_path("paper.toml");

fs::path scratch(const std::string& name) {
  return auv::test::scratch_dir("cli", name);
}

using auv::test::slurp;

// The paper scenario with one line replaced, written to `dir`/name.toml.
std::string variant(const fs::path& dir, const std::string& from, const std::string& to) {
  std::string text = slurp(kPaper);
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  const fs::path p = dir / "variant.toml";
  std::ofstream(p) << text;
  return p.string();
}

struct Result {
  int rc = -1;
  std::string err;
};

// Runs auv_sil with `args` inside `dir` (so a stray relative path lands there too).
Result sil(const fs::path& dir, const std::string& args) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = "cd '" + dir.string() + "' && " + std::string(AUV_SIL_EXE) + " " + args +
                          " > /dev/null 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err);
  fs::remove(err);
  return r;
}

// Number of entries under `dir` (recursively).
std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    ++n;
  }
  return n;
}

}  // namespace

TEST_CASE("duration override: only a finite number of seconds > 0") {
  double d = 0;
  REQUIRE(parse_duration_flag("--duration", "12.5", &d).empty());
  REQUIRE(d == 12.5);
  for (const char* bad : {"0", "-1", "-0", "nan", "NaN", "inf", "-inf", "1e400", "", "10s", "x"}) {
    INFO(bad);
    const std::string e = parse_duration_flag("--duration", bad, &d);
    REQUIRE(e.rfind("--duration: ", 0) == 0);
    REQUIRE(e.find("expected a finite number of seconds > 0") != std::string::npos);
  }
}

TEST_CASE("seed override: only an integer from 0 to 2^63 - 1, never capped") {
  std::uint64_t s = 0;
  REQUIRE(parse_seed_flag("--seed", "0", &s).empty());
  REQUIRE(s == 0);
  REQUIRE(parse_seed_flag("--seed", "9223372036854775807", &s).empty());
  REQUIRE(s == 9223372036854775807ULL);
  for (const char* bad : {"-1", "9223372036854775808", "18446744073709551616",
                          "99999999999999999999999", "1.5", "", " 3", "0x10"}) {
    INFO(bad);
    const std::string e = parse_seed_flag("--seed", bad, &s);
    REQUIRE(e.rfind("--seed: ", 0) == 0);
    REQUIRE(e.find("expected an integer in [0, 9223372036854775807]") != std::string::npos);
  }
}

TEST_CASE("scenario.name must be a plain folder name") {
  Scenario s = load_scenario(kPaper);
  REQUIRE(check_results_name(s).empty());
  for (const char* good : {"paper", "harder_sea", "run-2.v1", "a+b"}) {
    s.name = good;
    REQUIRE(check_results_name(s).empty());
  }
  for (const char* bad : {"", ".", "..", "../..", "a/b", "/tmp", ".hidden", "a b", "x\\y"}) {
    INFO(bad);
    s.name = bad;
    const std::string e = check_results_name(s);
    REQUIRE(e.find(kPaper + ": field 'scenario.name'") != std::string::npos);
  }
  s.name = std::string(101, 'a');
  REQUIRE_FALSE(check_results_name(s).empty());
}

TEST_CASE("a run's log must fit in memory, the bound is stated") {
  Scenario s = load_scenario(kPaper);
  REQUIRE(check_run_size(s).empty());
  // The paper run: 3001 control instants of 4 vehicles, a few MiB.
  REQUIRE(run_log_bytes(s) < 64.0 * 1024 * 1024);
  for (double d : {1e300, 1e9, std::numeric_limits<double>::infinity()}) {
    s.duration = d;
    const std::string e = check_run_size(s);
    INFO(e);
    REQUIRE(e.find("field 'scenario.duration'") != std::string::npos);
    REQUIRE(e.find("expected at most 4 GiB") != std::string::npos);
  }
}

TEST_CASE("a scenario path that is missing or a folder is named as such") {
  const fs::path dir = scratch("paths");
  REQUIRE(check_scenario_path(kPaper).empty());
  REQUIRE(check_scenario_path((dir / "nope.toml").string()) ==
          "--scenario " + (dir / "nope.toml").string() + ": no such file");
  REQUIRE(check_scenario_path(dir.string()).find("is a folder; expected a scenario file") !=
          std::string::npos);
}

TEST_CASE("run_compare refuses a bad scenario name or run length and writes nothing") {
  const fs::path dir = scratch("compare");
  const fs::path root = dir / "out";
  for (const auto& [from, to, what] :
       {std::tuple<std::string, std::string, std::string>{"name = \"paper\"", "name = \"../..\"",
                                                          "field 'scenario.name'"},
        {"name = \"paper\"", "name = \"\"", "field 'scenario.name'"},
        {"duration = 300.0", "duration = 1e300", "field 'scenario.duration'"},
        {"duration = 300.0", "duration = inf", "field 'scenario.duration'"}}) {
    INFO(to);
    CompareOptions o;
    o.scenario_path = variant(dir, from, to);
    o.out_root = root.string();
    o.plots = false;
    o.quiet = true;
    std::ostringstream out, err;
    REQUIRE(run_compare(o, out, err) == kExitBadInput);
    REQUIRE(err.str().find(what) != std::string::npos);
    REQUIRE_FALSE(fs::exists(root));
    MonteCarloOptions mc;
    mc.base = o;
    mc.seeds = 2;
    mc.self = AUV_SIL_EXE;
    std::ostringstream out2, err2;
    REQUIRE(run_montecarlo(mc, out2, err2) == kExitBadInput);
    REQUIRE(err2.str().find(what) != std::string::npos);
    REQUIRE_FALSE(fs::exists(root));
  }
}

TEST_CASE("auv_sil: every bad flag or file exits 2, names it and writes nothing") {
  const fs::path dir = scratch("exe");
  const std::string paper = " -s " + kPaper;
  const std::string out = " -o out --no-plots -q";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"run" + paper + " -o out --duration 0", "--duration: 0 is out of range"},
      {"run" + paper + " -o out --duration -5", "--duration: -5 is out of range"},
      {"run" + paper + " -o out --duration nan", "--duration: nan is out of range"},
      {"run" + paper + " -o out --duration inf", "--duration: inf is out of range"},
      {"run" + paper + " -o out --duration 1e300", "field 'scenario.duration' (or --duration)"},
      {"run" + paper + " -o out --duration ten", "--duration: \"ten\" is not a number"},
      {"run" + paper + " -o out --seed -1", "--seed: \"-1\" is not a valid seed"},
      {"run" + paper + " -o out --seed 9223372036854775808", "--seed: 9223372036854775808 is out"},
      {"run" + paper + " -o out --seed 99999999999999999999", "--seed: \"99999999999999999999\""},
      {"-q" + paper + " -o out --duration 0", "--duration: 0 is out of range"},
      {"compare" + paper + out + " --duration -1", "--duration: -1 is out of range"},
      {"compare" + paper + out + " --seed -1", "--seed: \"-1\" is not a valid seed"},
      {"montecarlo" + paper + " -o out -q --seeds 2 --duration nan", "--duration: nan is out"},
      {"montecarlo" + paper + " -o out -q --seeds 2 --first-seed -3", "--first-seed: \"-3\""},
      {"montecarlo" + paper + " -o out -q --seeds 0", "--seeds and -j must be >= 1"},
      {"run -s " + dir.string() + " -o out", "is a folder; expected a scenario file (TOML)"},
      {"run -s missing.toml -o out", "--scenario missing.toml: no such file"},
      {"compare -s missing.toml" + out, "--scenario missing.toml: no such file"},
      {"run" + paper + " -o out --no-such-flag", "no-such-flag"},
      {"run -o out", "--scenario is required"},
      {"", "Exit codes"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const Result r = sil(dir, c.args);
    INFO(r.err);
    REQUIRE(r.rc == kExitBadInput);
    REQUIRE(r.err.find(c.message) != std::string::npos);
    REQUIRE(entries(dir) == 0);
  }
  // A scenario name with a path in it, and an empty one: nothing outside (or inside) -o.
  const fs::path sub = dir / "a" / "b";
  fs::create_directories(sub);
  for (const char* name : {"../..", "", "x/../../.."}) {
    INFO(name);
    const std::string file =
        variant(dir, "name = \"paper\"", std::string("name = \"") + name + "\"");
    const Result r = sil(sub, "compare -s " + file + " -o out --no-plots -q --duration 1");
    INFO(r.err);
    REQUIRE(r.rc == kExitBadInput);
    REQUIRE(r.err.find(file + ": field 'scenario.name'") != std::string::npos);
    REQUIRE(entries(dir) == 3);  // a, a/b and the variant file
  }
}

TEST_CASE("auv_sil --help states the exit codes") {
  const fs::path dir = scratch("help");
  const std::string cmd = std::string(AUV_SIL_EXE) + " --help > '" + (dir / "h").string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  const std::string help = slurp(dir / "h");
  REQUIRE(help.find("Exit codes: 0 done; 2 bad input") != std::string::npos);
  REQUIRE(help.find("3 a run failed; 4 the") != std::string::npos);
}
