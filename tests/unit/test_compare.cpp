// SIL regression of the comparison: each scheme in the paper scenario,
// the results folder and its table, determinism, the harder sea, bad scheme names, and the
// Monte Carlo merge.
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim_host/compare/compare.hpp"
#include "sim_host/compare/summary_reader.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = auv::test::scenario_path("paper.toml");
const std::string kHarder = auv::test::scenario_path("harder_sea.toml");

fs::path scratch(const std::string& name) {
  return auv::test::scratch_dir("compare", name);
}

using auv::test::slurp;

CompareOptions quiet_compare(const std::string& scenario, const fs::path& folder) {
  CompareOptions o;
  o.scenario_path = scenario;
  o.folder = folder.string();
  o.plots = false;
  o.quiet = true;
  return o;
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

}  // namespace

TEST_CASE("Every scheme converges in the paper scenario and breaks no force limit") {
  const Scenario base = load_scenario(kPaper);
  // The paper's three schemes and the backstepping fallback (the comparison's extra row).
  std::vector<std::string> schemes = paper_schemes();
  schemes.push_back("backstepping");
  int ran = 0;
  for (const std::string& name : schemes) {
    Scenario s = base;
    s.scheme = name;
    const Summary sum = summarize(run_sil(s));
    INFO(format_summary(sum, name));
    // Converged = inside the 0.2 m / 0.05 rad band from some time on, to the end of the run.
    REQUIRE(sum.convergence_time >= 0);
    // Table 3's claim for the slowest scheme is 300 s; the run is 300 s long, so converging
    // at all means within the paper's envelope. The mean AUV 3 error after 130 s must then be
    // inside the band too (unless convergence came after 130 s).
    if (sum.convergence_time <= 130) REQUIRE(sum.tracked_mean_error <= 0.2);
    REQUIRE(sum.force_violations == 0);
    REQUIRE(sum.controller_faults == 0);
    REQUIRE(sum.state_violations == 0);
    ++ran;
  }
  REQUIRE(ran == static_cast<int>(schemes.size()));
}

TEST_CASE("compare writes the folder: every scheme's run and summary, the table, the scenario") {
  const fs::path dir = scratch("folder");
  CompareOptions o = quiet_compare(kPaper, dir);
  o.duration = 10;
  o.schemes = paper_schemes();
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 0);
  const std::string md = slurp(dir / "table.md");
  for (const std::string& name : paper_schemes()) {
    REQUIRE(fs::exists(dir / name / "run.csv"));
    const SchemeRow row = read_summary_row((dir / name / "summary.json").string());
    REQUIRE(row.available);
    REQUIRE(md.find("| " + paper_label(name) + " " + name) != std::string::npos);
  }
  REQUIRE(md.find("not available") == std::string::npos);
  REQUIRE(fs::exists(dir / "table.csv"));
  // The kept scenario is the one that ran: its duration is the --duration override, and the
  // summaries name the seed and the override.
  const Scenario kept = load_scenario((dir / "scenario.toml").string());
  const Scenario source = load_scenario(kPaper);
  REQUIRE(kept.duration == 10);
  REQUIRE(kept.seed == source.seed);
  REQUIRE(kept.vehicles.size() == source.vehicles.size());
  REQUIRE(slurp(dir / "scenario.toml").find("--duration 10") != std::string::npos);
  const std::string json = slurp(dir / "astasmc" / "summary.json");
  REQUIRE(json.find("\"seed\": " + std::to_string(source.seed) + ",") != std::string::npos);
  REQUIRE(json.find("\"overrides\": \"--duration 10\"") != std::string::npos);
}

TEST_CASE("without overrides the results keep the scenario file as given") {
  const fs::path dir = scratch("no_overrides");
  CompareOptions o = quiet_compare(kPaper, dir);
  o.schemes = {"backstepping"};
  // A copy of the paper scenario with a short duration in the file itself.
  std::string text = slurp(kPaper);
  const std::size_t at = text.find("duration = 300.0");
  REQUIRE(at != std::string::npos);
  text.replace(at, 16, "duration = 5.0  ");
  const fs::path file = dir / "short.toml";
  std::ofstream(file) << text;
  o.scenario_path = file.string();
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 0);
  REQUIRE(slurp(dir / "scenario.toml") == text);
  REQUIRE(slurp(dir / "backstepping" / "summary.json").find("\"overrides\": \"\"") !=
          std::string::npos);
}

TEST_CASE("Same seed => identical table bytes, another seed changes the harder sea") {
  const fs::path a = scratch("det_a"), b = scratch("det_b"), c = scratch("det_c");
  auto run = [](const fs::path& dir, long long seed) {
    CompareOptions o = quiet_compare(kHarder, dir);
    o.duration = 40;
    o.seed = seed;
    o.schemes = {"astasmc", "backstepping"};
    std::ostringstream out, err;
    REQUIRE(run_compare(o, out, err) == 0);
  };
  run(a, 7);
  run(b, 7);
  run(c, 8);
  for (const char* f : {"table.md", "table.csv", "astasmc/summary.json", "astasmc/run.csv",
                        "backstepping/summary.json"}) {
    INFO(f);
    REQUIRE(slurp(a / f) == slurp(b / f));
  }
  // The harder sea draws plant parameters and navigation noise from the seed.
  REQUIRE(slurp(a / "astasmc/run.csv") != slurp(c / "astasmc/run.csv"));
}

TEST_CASE("The harder sea runs for every scheme and the table has every column") {
  const fs::path dir = scratch("harder");
  CompareOptions o = quiet_compare(kHarder, dir);
  o.schemes = paper_schemes();
  o.schemes.push_back("backstepping");
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 0);
  std::ifstream csv(dir / "table.csv");
  std::string header, line;
  std::getline(csv, header);
  const std::vector<std::string> cols = csv_fields(header);
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    REQUIRE(std::find(cols.begin(), cols.end(), metric_info(c).key) != cols.end());
  }
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    const std::vector<std::string> f = csv_fields(line);
    REQUIRE(f.size() == cols.size());
    ++rows;
    REQUIRE(f[2] == "1");  // every scheme ran
    for (std::size_t c = 0; c < kMetricCount; ++c) {
      INFO(f[0] << " " << metric_info(c).key);
      // The limit ratios exist where a limit file covers the plant (test_in_box_limit).
      if (c == kLimitRatio || c == kFleetLimitRatio) continue;
      // Only scheme (a) has the Lyapunov constraints (16'), (23') to check.
      const bool exists = c != kLyapunovViolations || f[0] == "hierarchical_dlmpc";
      REQUIRE(f[6 + c].empty() == !exists);
    }
  }
  REQUIRE(rows == o.schemes.size());
  // The thrust limit of the harder sea (250 N) is reached in the transient and never exceeded.
  const SchemeRow r = read_summary_row((dir / "astasmc" / "summary.json").string());
  REQUIRE(r.values[kPeakForce] == Approx(250.0));
  REQUIRE(r.values[kForceViolations] == 0);
  const std::string terminal = out.str();
  REQUIRE(terminal.empty());  // quiet
}

TEST_CASE("A scenario or a --schemes list naming an unknown scheme is rejected clearly") {
  const fs::path dir = scratch("unknown");
  std::string text = slurp(kPaper);
  const std::string from = "scheme = \"backstepping\"";
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(), "scheme = \"fancy_mpc\"");
  const fs::path bad = dir / "bad.toml";
  std::ofstream(bad) << text;
  CompareOptions o = quiet_compare(bad.string(), dir / "out");
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 2);
  const std::string msg = err.str();
  INFO(msg);
  REQUIRE(msg.find(bad.string()) != std::string::npos);
  REQUIRE(msg.find("field 'scenario.scheme'") != std::string::npos);
  REQUIRE(msg.find("unknown scheme \"fancy_mpc\"") != std::string::npos);
  REQUIRE(msg.find("astasmc") != std::string::npos);
  REQUIRE(!fs::exists(dir / "out" / "table.md"));

  REQUIRE_THROWS_WITH(parse_scheme_list("a,fancy_mpc"),
                      Catch::Contains("--schemes: unknown scheme \"fancy_mpc\""));
  REQUIRE(parse_scheme_list("a, b,c,backstepping,c") ==
          std::vector<std::string>{"hierarchical_dlmpc", "conventional_dlmpc", "astasmc",
                                   "backstepping"});
}

TEST_CASE("summary.json reads back into the same table row") {
  Scenario s = load_scenario(kPaper);
  s.scheme = "astasmc";
  s.duration = 20;
  const Summary sum = summarize(run_sil(s));
  const fs::path dir = scratch("roundtrip");
  std::ofstream(dir / "summary.json") << summary_json(sum, s.name, s.scheme, s.seed, "");
  const SchemeRow back = read_summary_row((dir / "summary.json").string());
  const SchemeRow direct = row_from_summary("astasmc", sum);
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    INFO(metric_info(c).key);
    if (std::isinf(direct.values[c]) || std::isnan(direct.values[c])) {
      REQUIRE(std::isinf(back.values[c]) == std::isinf(direct.values[c]));
    } else {
      // summary_json prints 9 significant digits.
      REQUIRE(back.values[c] == Approx(direct.values[c]).epsilon(1e-8));
    }
  }
}

TEST_CASE("Monte Carlo: command list, and the merge gives the median and worst of 3 seeds") {
  const fs::path dir = scratch("mc");
  MonteCarloOptions mc;
  mc.base.scenario_path = kHarder;
  mc.base.folder = dir.string();
  mc.base.schemes = {"astasmc", "backstepping"};
  mc.base.duration = 30;
  mc.seeds = 3;
  mc.first_seed = 11;
  mc.self = "/opt/auv/bin/auv_sil";
  mc.emit_commands = true;
  std::ostringstream cmds, err;
  REQUIRE(run_montecarlo(mc, cmds, err) == 0);
  std::vector<std::string> lines;
  {
    std::stringstream ss(cmds.str());
    std::string l;
    while (std::getline(ss, l)) lines.push_back(l);
  }
  REQUIRE(lines.size() == 3);
  for (int k = 0; k < 3; ++k) {
    const std::string seed = std::to_string(11 + k);
    REQUIRE(lines[k].rfind("/opt/auv/bin/auv_sil compare --scenario ", 0) == 0);
    REQUIRE(lines[k].find("--seed " + seed + " ") != std::string::npos);
    REQUIRE(lines[k].find("seed_00" + seed) != std::string::npos);
    REQUIRE(lines[k].find("--only astasmc,backstepping") != std::string::npos);
  }

  // Run the three jobs in-process (what each emitted command does), then merge.
  for (int k = 0; k < 3; ++k) {
    CompareOptions o = quiet_compare(kHarder, dir / ("seed_00" + std::to_string(11 + k)));
    o.seed = 11 + k;
    o.duration = 30;
    o.schemes = mc.base.schemes;
    std::ostringstream out, e;
    REQUIRE(run_compare(o, out, e) == 0);
    // Each seed folder keeps the scenario as it ran (seed and duration) and says so.
    const fs::path seed_dir = dir / ("seed_00" + std::to_string(11 + k));
    const Scenario kept = load_scenario((seed_dir / "scenario.toml").string());
    REQUIRE(kept.seed == static_cast<std::uint64_t>(11 + k));
    REQUIRE(kept.duration == 30);
    REQUIRE(slurp(seed_dir / "astasmc" / "summary.json")
                .find("\"seed\": " + std::to_string(11 + k) + ",") != std::string::npos);
  }
  std::size_t seeds = 0;
  const std::vector<SchemeRow> rows = merge_directory(dir.string(), &seeds);
  REQUIRE(seeds == 3);
  REQUIRE(rows.size() == 2);
  REQUIRE(rows[0].scheme == "astasmc");  // paper schemes first
  for (const SchemeRow& m : rows) {
    REQUIRE(m.samples == 3);
    std::vector<SchemeRow> per;
    for (int k = 0; k < 3; ++k) {
      per.push_back(read_summary_row(
          (dir / ("seed_00" + std::to_string(11 + k)) / m.scheme / "summary.json").string()));
    }
    for (std::size_t c = 0; c < kMetricCount; ++c) {
      std::vector<double> v = {per[0].values[c], per[1].values[c], per[2].values[c]};
      std::sort(v.begin(), v.end());
      INFO(m.scheme << " " << metric_info(c).key);
      // Merged over every (seed, vehicle) instead: test_in_box_limit.
      if (c == kLimitRatio) continue;
      if (std::isnan(v[0])) continue;
      REQUIRE((m.values[c] == v[1] || (std::isinf(v[1]) && std::isinf(m.values[c]))));
      REQUIRE((m.worst[c] == v[2] || (std::isinf(v[2]) && std::isinf(m.worst[c]))));
    }
  }
  std::ostringstream out, e;
  REQUIRE(run_merge(dir.string(), true, out, e) == 0);
  const std::string md = slurp(dir / "mc_table.md");
  REQUIRE(md.find("median / worst") != std::string::npos);
  REQUIRE(md.find("(3 seeds)") != std::string::npos);
  // An empty folder has nothing to merge: a clear error, not an empty table.
  const fs::path empty = scratch("mc_empty");
  std::ostringstream o2, e2;
  REQUIRE(run_merge(empty.string(), true, o2, e2) == 4);
  REQUIRE(e2.str().find("no seed_*/<scheme>/summary.json") != std::string::npos);
}

TEST_CASE("Without Python/matplotlib the compare still finishes, prints the table, says so") {
  const fs::path dir = scratch("noplot");
  CompareOptions o = quiet_compare(kPaper, dir);
  o.quiet = false;
  o.plots = true;
  o.duration = 5;
  o.plot_script = std::string(AUV_SOURCE_DIR) + "/scripts/plot_results.py";
  o.python = "/nonexistent/python3";
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 0);
  const std::string text = out.str();
  REQUIRE(text.find("paper's Table 3 beside ours") != std::string::npos);
  REQUIRE(text.find("(c) astasmc") != std::string::npos);
  REQUIRE(text.find("figures: not produced: /nonexistent/python3 not found") != std::string::npos);
  REQUIRE(fs::exists(dir / "table.md"));
  REQUIRE_FALSE(fs::exists(dir / "figures"));
}

TEST_CASE("scheme (a) stays within its stated bounds in the paper scenario") {
  // Bounds stated in docs/results.md ("Regression bounds of scheme (a)"): convergence no
  // earlier than the velocity box's straight-line limit (~11 s, AUV 1; docs/paper_gaps.md) and
  // no later than 13 s (measured 13.0 s); steady AUV-3 error at most 10 um (measured 7.9 um in
  // double; the float build's rounding noise is larger); no force, velocity-box or state-box
  // violation of the true state, at the control instants or between them (the velocity layer's
  // first-force box keeps the one-step velocity inside the box, docs/solver.md); every step's
  // Lyapunov constraints (16'), (23') hold.
  Scenario s = load_scenario(kPaper);
  s.scheme = "hierarchical_dlmpc";
  const RunLog log = run_sil(s);
  const Summary sum = summarize(log);
  INFO(format_summary(sum, "hierarchical_dlmpc"));
  REQUIRE(sum.convergence_time >= 11.0);
  REQUIRE(sum.convergence_time <= 13.0 + 1e-9);
  REQUIRE(sum.tracked_mean_error <= (sizeof(auv::real_t) == 8 ? 10e-6 : 30e-6));
  REQUIRE(sum.force_violations == 0);
  REQUIRE(sum.velocity_violations == 0);
  REQUIRE(sum.state_violations == 0);
  REQUIRE(sum.force_time_outside == 0);
  REQUIRE(sum.velocity_time_outside == 0);
  REQUIRE(sum.state_time_outside == 0);
  REQUIRE(sum.lyapunov_checked == static_cast<long>(log.steps.size() * sum.vehicles));
  REQUIRE(sum.lyapunov_violations == 0);
  const double tol = sizeof(auv::real_t) == 8 ? 1e-9 : 1e-4;
  for (const auto& row : log.steps) {
    for (const VehicleSample& v : row) {
      REQUIRE_FALSE(v.diag.mpc_fallback);
      const double bp = static_cast<double>(v.diag.v_p_rate_bound);
      const double bv = static_cast<double>(v.diag.v_v_rate_bound);
      REQUIRE(static_cast<double>(v.diag.v_p_rate_cmd) <= bp + tol * (1.0 + std::fabs(bp)));
      REQUIRE(static_cast<double>(v.diag.v_v_rate_cmd) <= bv + tol * (1.0 + std::fabs(bv)));
    }
  }
}

TEST_CASE("plant-rate box metrics count the time outside between samples and the largest excess") {
  RunLog log;
  log.nu_max = (Vec5d() << 2, 1.2, 0.7, 0.1, 0.3).finished();
  log.tau_max = Vec5d::Constant(500);
  log.z_min = -200, log.z_max = 50, log.theta_max = 0.6;
  log.plant_rate.step = 0.01;
  // One control sample, inside every box: the 10 Hz counts see nothing.
  VehicleSample inside;
  inside.eta = Vec5d::Zero();
  inside.nu = Vec5d::Zero();
  inside.tau_cmd = inside.tau_applied = inside.tau_d_true = Vec5d::Zero();
  inside.eta_ref = inside.eta_error = Vec5d::Zero();
  inside.position_error = 0;
  log.t = {0.0};
  log.steps = {{inside}};
  // Ten plant steps: surge 2.1 m/s in three (5 % over), pitch 0.65 rad in two, depth 51 m in one
  // of those two, yaw moment 510 N m held in one.
  for (int k = 0; k < 10; ++k) {
    Vec5d eta = Vec5d::Zero(), nu = Vec5d::Zero(), tau = Vec5d::Zero();
    if (k < 3) nu[0] = 2.1;
    if (k == 4 || k == 5) eta[3] = -0.65;
    if (k == 5) eta[2] = 51;
    if (k == 7) tau[4] = 510;
    nu[4] = -0.3;  // on the bound is inside
    log.check_plant_step(eta, nu, tau);
  }
  const Summary s = summarize(log);
  REQUIRE(s.velocity_violations == 0);
  REQUIRE(s.state_violations == 0);
  REQUIRE(s.force_violations == 0);
  REQUIRE(s.velocity_time_outside == Approx(0.03));
  REQUIRE(s.state_time_outside == Approx(0.02));
  REQUIRE(s.force_time_outside == Approx(0.01));
  REQUIRE(s.velocity_excess[0] == Approx(0.1));
  REQUIRE(s.velocity_excess.tail<4>().isZero());
  REQUIRE(s.velocity_excess_share == Approx(0.05));
  REQUIRE(s.pitch_excess == Approx(0.05));
  REQUIRE(s.depth_excess == Approx(1.0));
  REQUIRE(s.force_excess == Approx(10.0));
  // The figures survive the summary file the Monte Carlo merge reads back.
  const fs::path dir = scratch("plant_rate");
  const fs::path f = dir / "summary.json";
  std::ofstream(f) << summary_json(s, "synthetic", "astasmc", 1, "");
  const SchemeRow r = read_summary_row(f.string());
  REQUIRE(r.values[kVelocityTimeOutside] == Approx(0.03));
  REQUIRE(r.values[kVelocityExcess] == Approx(5.0));
  REQUIRE(r.values[kStateTimeOutside] == Approx(0.02));
  REQUIRE(r.values[kForceTimeOutside] == Approx(0.01));
  REQUIRE(std::isnan(r.values[kLyapunovViolations]));  // not scheme (a): nothing checked
}
