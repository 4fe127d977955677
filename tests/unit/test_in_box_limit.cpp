// The in-box limit as the comparison table uses it (sim_host/compare/in_box_limit.hpp): limit
// files are tied to the plant they were computed for, the ratio columns are computed from the
// run's own per-vehicle convergence times, and the Monte Carlo merge takes the median over every
// (seed, vehicle). The limit itself (IPOPT) is tested in tests/ipopt/test_min_time.cpp.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "firmware/reference/path.hpp"
#include "sim_host/compare/in_box_limit.hpp"
#include "sim_host/compare/metric_table.hpp"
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

Summary summary_with(std::vector<double> conv, std::vector<double> limit) {
  Summary s;
  s.vehicles = conv.size();
  s.duration = 300;
  s.convergence_time = 0;
  for (double t : conv) s.convergence_time = std::max(s.convergence_time, t);
  if (std::find(conv.begin(), conv.end(), -1.0) != conv.end()) s.convergence_time = -1;
  s.vehicle_convergence_time = std::move(conv);
  s.vehicle_limit_time = std::move(limit);
  return s;
}

}  // namespace

TEST_CASE("A limit fingerprint follows the plant, the slot and the boxes, not the controller") {
  Scenario paper = load_scenario(kPaper);
  const std::string fp = limit_fingerprint(paper, 0);
  REQUIRE(fp.size() == 16);
  // The paper plant has no random part: every seed is the same problem.
  Scenario other_seed = paper;
  other_seed.seed = 7;
  REQUIRE(limit_fingerprint(other_seed, 0) == fp);
  // Controller-only changes keep it.
  Scenario scheme = paper;
  scheme.scheme = "astasmc";
  REQUIRE(limit_fingerprint(scheme, 0) == fp);
  // Vehicles differ (initial pose, slot); a box or the plant changes it.
  REQUIRE(limit_fingerprint(paper, 1) != fp);
  Scenario box = paper;
  box.nu_max[0] *= 0.9;
  REQUIRE(limit_fingerprint(box, 0) != fp);
  Scenario heavier = paper;
  heavier.mass_scale *= 1.01;
  REQUIRE(limit_fingerprint(heavier, 0) != fp);
  // The harder sea draws its plant from the seed.
  Scenario h1 = load_scenario(kHarder), h2 = h1;
  h2.seed = h1.seed + 1;
  REQUIRE(limit_fingerprint(h1, 0) != limit_fingerprint(h2, 0));
}

TEST_CASE("Limit files: round trip, unknown plants give no limit, malformed files are named") {
  const fs::path dir = auv::test::scratch_dir("in_box_limit", "files");
  const Scenario s = load_scenario(kPaper);
  LimitRow a;
  a.fingerprint = limit_fingerprint(s, 0);
  a.seed = 1;
  a.vehicle = 1;
  a.time = 11.5;
  a.status = "optimal";
  a.intervals = 80;
  a.hold = 5;
  LimitRow b = a;
  b.fingerprint = limit_fingerprint(s, 1);
  b.vehicle = 2;
  b.status = "iteration limit";  // not a solved point: never used as the limit
  LimitRow c = a;
  c.fingerprint = "0123456789abcdef";  // another plant
  c.vehicle = 3;
  const fs::path f = dir / "limits.csv";
  std::ofstream(f) << "# comment\n"
                   << limit_file_header() << "\n"
                   << limit_row_csv(a) << "\n"
                   << limit_row_csv(b) << "\n"
                   << limit_row_csv(c) << "\n";
  const std::vector<LimitRow> rows = read_limit_file(f.string());
  REQUIRE(rows.size() == 3);
  REQUIRE(rows[0].time == Approx(11.5));
  const std::vector<double> t = vehicle_limits(s, rows);
  REQUIRE(t.size() == 4);
  REQUIRE(t[0] == Approx(11.5));
  REQUIRE(std::isnan(t[1]));
  REQUIRE(std::isnan(t[2]));
  REQUIRE(std::isnan(t[3]));

  REQUIRE(read_limit_file((dir / "absent.csv").string()).empty());
  std::ofstream(dir / "bad.csv") << limit_file_header() << "\n"
                                 << a.fingerprint << ",1,1,fast,optimal,80,5,0,0,0\n";
  REQUIRE_THROWS_WITH(read_limit_file((dir / "bad.csv").string()),
                      Catch::Contains("bad.csv:2") && Catch::Contains("'t_min_s'"));
  std::ofstream(dir / "header.csv") << "t_min\n";
  REQUIRE_THROWS_WITH(read_limit_file((dir / "header.csv").string()),
                      Catch::Contains("header.csv:1") && Catch::Contains("expected the header"));
  REQUIRE(limit_file_for("/x/y/paper.toml") == "/x/y/limits/paper.csv");
}

TEST_CASE("The ratio columns are computed from the run's convergence times and the limits") {
  const double nan = std::nan("");
  // Ratios 2, 3, 1.5 and one vehicle without a limit: median 2, no fleet ratio.
  SchemeRow r = row_from_summary("x", summary_with({10, 12, 6, 9}, {5, 4, 4, nan}));
  REQUIRE(r.limit_ratios.size() == 3);
  REQUIRE(r.values[kLimitRatio] == Approx(2.0));
  REQUIRE(std::isnan(r.values[kFleetLimitRatio]));
  // Every limit known: the fleet ratio is the fleet's time over the slowest vehicle's limit;
  // an even count takes the mean of the two middle ratios.
  r = row_from_summary("x", summary_with({10, 12, 6, 9}, {5, 4, 4, 9}));
  REQUIRE(r.values[kLimitRatio] == Approx(0.5 * (1.5 + 2.0)));
  REQUIRE(r.values[kFleetLimitRatio] == Approx(12.0 / 9.0));
  // A vehicle that never converges has an infinite ratio.
  r = row_from_summary("x", summary_with({10, -1, 6}, {5, 4, 4}));
  REQUIRE(std::isinf(r.values[kLimitRatio]) == false);
  REQUIRE(r.values[kLimitRatio] == Approx(2.0));
  REQUIRE(std::isinf(r.values[kFleetLimitRatio]));
  // No limit file: the columns do not exist.
  r = row_from_summary("x", summary_with({10, 12}, {}));
  REQUIRE(std::isnan(r.values[kLimitRatio]));
  REQUIRE(std::isnan(r.values[kFleetLimitRatio]));

  // The summary carries both sides, and the merge takes the median over (seed, vehicle), not the
  // median of the per-seed medians: seeds {1, 1, 5} and {2, 2, 2} -> 2 (medians 1 and 2 -> 1).
  const fs::path dir = auv::test::scratch_dir("in_box_limit", "merge");
  std::ofstream(dir / "s1.json") << summary_json(summary_with({1, 1, 5}, {1, 1, 1}), "t", "x", 1,
                                                 "");
  std::ofstream(dir / "s2.json") << summary_json(summary_with({2, 2, 2}, {1, 1, 1}), "t", "x", 2,
                                                 "");
  const SchemeRow s1 = read_summary_row((dir / "s1.json").string());
  const SchemeRow s2 = read_summary_row((dir / "s2.json").string());
  REQUIRE(s1.values[kLimitRatio] == Approx(1.0));
  const SchemeRow m = merge_rows("x", {s1, s2});
  REQUIRE(m.limit_ratios.size() == 6);
  REQUIRE(m.values[kLimitRatio] == Approx(2.0));
  REQUIRE(m.worst[kLimitRatio] == Approx(5.0));
}

TEST_CASE("The shipped paper limit file covers the paper scenario's vehicles") {
  // If this fails, the paper scenario's plant, slots or boxes changed since the limit was
  // computed: rerun the command at the top of the file (docs/results.md, "The in-box limit").
  const Scenario s = load_scenario(kPaper);
  const std::string file = limit_file_for(kPaper);
  INFO(file);
  const std::vector<double> t = vehicle_limits(s, read_limit_file(file));
  for (std::size_t i = 0; i < t.size(); ++i) {
    INFO("AUV " << i + 1);
    CHECK(t[i] > 0);
  }
}

TEST_CASE("The shipped harder-sea limit file covers seeds 1-16, no faster than a straight line") {
  // The harder sea draws each vehicle's plant from the seed: one solved row per (seed, vehicle)
  // of the 16-seed campaign (docs/results.md, "The in-box limit"). No limit can beat going
  // straight at the largest speed the linear velocity box allows, minus the band.
  const Scenario base = load_scenario(kHarder);
  const std::vector<LimitRow> rows = read_limit_file(limit_file_for(kHarder));
  for (long long seed = 1; seed <= 16; ++seed) {
    Scenario s = base;
    s.seed = static_cast<decltype(s.seed)>(seed);
    const std::vector<double> t = vehicle_limits(s, rows);
    for (std::size_t i = 0; i < t.size(); ++i) {
      INFO("seed " << seed << ", AUV " << i + 1 << ": limit " << t[i] << " s");
      REQUIRE(t[i] > 0);
      const ControllerConfig c = controller_config(s, i);
      const ReferenceSample ref = reference_at(c.reference, static_cast<real_t>(t[i]));
      const Vec5d slot = ref.eta.cast<double>() + c.offset.cast<double>();
      const double dist = (slot.head<3>() - s.vehicles[i].eta0.head<3>()).norm();
      CHECK(t[i] >= (dist - 0.2) / s.nu_max.head<3>().norm());
    }
  }
}
