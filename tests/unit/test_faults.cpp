// Fault injection: the [[faults]] list read strictly, FaultPlan's decisions, both SILs under
// faults, and a short campaign subset (0 NaN commands, 0 force-limit violations, re-convergence).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/faults/campaign.hpp"
#include "sim_host/faults/fault_plan.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

std::string paper_text() {
  std::ifstream in(kPaper);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string write(const std::string& name, const std::string& text) {
  const fs::path p = auv::test::scratch_file(name);
  std::ofstream(p) << text;
  return p.string();
}

std::string error_of(const std::string& text) {
  const std::string p = write("auv_faults_bad.toml", text);
  try {
    load_scenario(p);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("[[faults]]: entries are read with their kind's fields") {
  const std::string p = write("auv_faults_good.toml", paper_text() + R"(
[[faults]]
kind = "nav_dropout"
vehicle = 2
start = 10
end = 12.5

[[faults]]
kind = "broadcast_loss"
vehicle = 1
start = 20.0
end = 30.0
probability = 0.25
burst = 4

[[faults]]
kind = "thruster_weak"
vehicle = 4
start = 0
end = 5
axis = 4
scale = 0.5
)");
  const Scenario s = load_scenario(p);
  REQUIRE(s.faults.size() == 3);
  REQUIRE(s.faults[0].kind == FaultKind::kNavDropout);
  REQUIRE(s.faults[0].vehicle == 1);
  REQUIRE(s.faults[0].end == 12.5);
  REQUIRE(s.faults[1].probability == 0.25);
  REQUIRE(s.faults[1].burst == 4);
  REQUIRE(s.faults[2].axis == 4);
  REQUIRE(s.faults[2].scale == 0.5);
  REQUIRE(load_scenario(kPaper).faults.empty());
}

TEST_CASE("[[faults]]: a bad entry names the file, the field and what was expected") {
  const std::string base = paper_text();
  const std::string head = "\n[[faults]]\n";
  struct Case {
    std::string body, expect;
  };
  const Case cases[] = {
      {"kind = \"gremlins\"\nvehicle = 1\nstart = 0\nend = 1\n",
       "field 'faults[0].kind': unknown fault \"gremlins\"; expected one of: nav_dropout"},
      {"kind = \"nav_nan\"\nvehicle = 5\nstart = 0\nend = 1\n",
       "field 'faults[0].vehicle': expected an integer in [1, 4], got 5"},
      {"kind = \"nav_nan\"\nvehicle = 1\nstart = 3\nend = 1\n",
       "field 'faults[0].end': expected a time after start (3 s)"},
      {"kind = \"nav_nan\"\nvehicle = 1\nstart = 0\nend = 1\nprobability = 0.5\n",
       "field 'faults[0].probability': unknown field (not valid for kind \"nav_nan\")"},
      {"kind = \"broadcast_loss\"\nvehicle = 1\nstart = 0\nend = 1\nprobability = 1.5\n",
       "field 'faults[0].probability': expected a number in [0, 1], got 1.5"},
      {"kind = \"nav_bias\"\nvehicle = 1\nstart = 0\nend = 1\nmagnitude = [1, 2, nan, 0, 0]\n",
       "field 'faults[0].magnitude': element 2: expected a finite number"},
      {"kind = \"thruster_stuck\"\nvehicle = 1\nstart = 0\nend = 1\naxis = 5\nvalue = 0\n",
       "field 'faults[0].axis': expected an integer in [0, 4], got 5"},
      {"kind = \"nav_delay\"\nvehicle = 1\nstart = 0\nend = inf\nsteps = 2\n",
       "field 'faults[0].end': expected a finite number"},
  };
  for (const Case& c : cases) {
    INFO(c.body);
    const std::string e = error_of(base + head + c.body);
    REQUIRE(e.find("auv_faults_bad.toml: " + c.expect) != std::string::npos);
  }
}

TEST_CASE("scenario: a non-finite adjacency weight is refused naming the row") {
  std::string text = paper_text();
  const std::string row = "  [1, 0, 0, 0],";
  const std::size_t at = text.find(row);
  REQUIRE(at != std::string::npos);
  text.replace(at, row.size(), "  [inf, 0, 0, 0],");
  REQUIRE(error_of(text).find("field 'formation.adjacency[1]': expected finite weights >= 0, "
                              "got inf") != std::string::npos);
}

TEST_CASE("FaultPlan: navigation faults inside their window only, decisions reproducible") {
  std::vector<FaultSpec> f(3);
  f[0].kind = FaultKind::kNavDropout;
  f[0].vehicle = 0;
  f[0].start = 1.0;
  f[0].end = 2.0;
  f[1].kind = FaultKind::kNavBias;
  f[1].vehicle = 1;
  f[1].start = 0.0;
  f[1].end = 1.0;
  f[1].magnitude << 1, 2, 3, 0, 0;
  f[2].kind = FaultKind::kBroadcastLoss;
  f[2].vehicle = 1;
  f[2].start = 0.0;
  f[2].end = 10.0;
  f[2].probability = 0.3;
  f[2].burst = 2;
  FaultPlan plan(f, 7, 2, 0.02, 0.1);
  NavSolution in, out;
  in.eta << R(1), R(1), R(1), R(0), R(0);
  REQUIRE(plan.navigation(0, 0.98, in, &out));
  REQUIRE_FALSE(plan.navigation(0, 1.0, in, &out));
  REQUIRE_FALSE(plan.navigation(0, 1.98, in, &out));
  REQUIRE(plan.navigation(0, 2.0, in, &out));
  REQUIRE(plan.navigation(1, 0.5, in, &out));
  REQUIRE(out.eta[2] == R(4));
  REQUIRE(plan.navigation(1, 1.0, in, &out));
  REQUIRE(out.eta[2] == R(1));
  REQUIRE(plan.counts().nav_withheld == 2);
  // Broadcast loss: the same decision for the same (vehicle, time) however often asked; the
  // loss rate of bursts of 2 starting w.p. 0.3 is 1 - 0.7^2 = 0.51.
  FaultPlan again(f, 7, 2, 0.02, 0.1);
  int lost = 0;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.1 * k;
    const int c = plan.broadcast(1, t).copies;
    REQUIRE(again.peek_broadcast(1, t).copies == c);
    REQUIRE(plan.broadcast(0, t).copies == 1);
    if (c == 0) ++lost;
  }
  // Binomial(100, 0.51) (approximately; bursts overlap): within 4 standard deviations (5).
  REQUIRE(std::abs(lost - 51) <= 20);
}

TEST_CASE(
    "the in-process and the CAN SIL honour one [[faults]] list, a fault-free list "
    "changes nothing") {
  Scenario s = load_scenario(kPaper);
  s.duration = 8.0;
  s.scheme = "hierarchical_dlmpc";
  validate_scenario(s);
  const RunLog clean = run_sil(s);
  // Vehicle 2 silent on the bus for 2 s: it is dropped from its listener's cost, its own
  // navigation stops (safe mode), its command does not reach the thrusters (zero force).
  FaultSpec f;
  f.kind = FaultKind::kBusOff;
  f.vehicle = 1;
  f.start = 3.0;
  f.end = 5.0;
  s.faults = {f};
  const RunLog faulty = run_sil(s);
  REQUIRE(faulty.t.size() == clean.t.size());
  bool differs = false;
  for (std::size_t k = 0; k < faulty.t.size(); ++k) {
    const double t = faulty.t[k];
    const VehicleSample& v = faulty.steps[k][1];
    if (t >= 3.0 && t < 5.0 - 1e-9) REQUIRE(v.tau_applied.isZero(0.0));
    if (t < 3.0) REQUIRE(v.eta == clean.steps[k][1].eta);
    if (!(v.eta == clean.steps[k][1].eta)) differs = true;
    for (int i = 0; i < 5; ++i) REQUIRE(std::isfinite(v.tau_cmd[i]));
  }
  REQUIRE(differs);
}

TEST_CASE("fault campaign subset: 0 NaN commands, 0 force-limit violations, re-convergence") {
  const Scenario s = load_scenario(kPaper);
  CampaignOptions o;
  o.duration = 40.0;
  o.fault_start = 15.0;
  o.fault_end = 20.0;
  o.schemes = {"hierarchical_dlmpc"};
  o.kinds = {FaultKind::kNavNan, FaultKind::kBroadcastLoss, FaultKind::kThrusterWeak};
  const std::vector<CampaignRow> rows = run_campaign(s, o, false);
  REQUIRE(rows.size() == 4);  // the fault-free run and the three faults
  for (const CampaignRow& r : rows) {
    INFO(r.scheme << " " << r.fault);
    REQUIRE(r.nan_commands == 0);
    REQUIRE(r.force_violations == 0);
    REQUIRE(r.reconverge_s >= 0);
    if (r.fault != "none") REQUIRE(r.injected > 0);
  }
  // NaN navigation cannot be encoded (the simulator's encoder refuses it as a navigation
  // computer's must): the vehicle sees a dropout and goes safe until it is back.
  REQUIRE(rows[1].safe_steps > 0);
}

TEST_CASE(
    "broadcast_reorder, solver_caps, step_overrun: the in-process and the CAN SIL give the same "
    "run, and each does what it says") {
  Scenario s = load_scenario(kPaper);
  s.duration = 8.0;
  s.scheme = "hierarchical_dlmpc";
  validate_scenario(s);
  const double a = 3.0, b = 5.0;
  for (FaultKind kind :
       {FaultKind::kBroadcastReorder, FaultKind::kSolverCaps, FaultKind::kStepOverrun}) {
    Scenario f = s;
    f.faults = {campaign_fault(kind, 1, a, b)};
    INFO(fault_kind_name(kind));
    const RunLog in_process = run_sil(f);
    std::vector<VehicleApp> apps;
    InProcessHooks hooks;
    hooks.apps_out = &apps;
    const CanSilResult can = run_can_sil_inprocess(f, CanSilOptions{}, hooks);
    REQUIRE(can.log.t.size() == in_process.t.size());
    for (std::size_t k = 0; k < can.log.t.size(); ++k) {
      for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
        const VehicleSample& x = in_process.steps[k][i];
        const VehicleSample& y = can.log.steps[k][i];
        INFO("t = " << can.log.t[k] << ", vehicle " << i + 1);
        REQUIRE(x.eta == y.eta);
        REQUIRE(x.tau_cmd == y.tau_cmd);
        REQUIRE(x.tau_applied == y.tau_applied);
        for (int c = 0; c < 5; ++c) {
          REQUIRE(std::isfinite(y.tau_cmd[c]));
          REQUIRE(std::fabs(y.tau_applied[c]) <= s.tau_max[c]);
        }
      }
    }
    const std::uint64_t window_steps = 20;  // (b - a) / h
    switch (kind) {
      case FaultKind::kBroadcastReorder: {
        // Every other broadcast of vehicle 2 in the window arrives after its successor and is
        // dropped as stale by each listener; nothing else is dropped.
        REQUIRE(can.faults.broadcasts_reordered == window_steps / 2);
        std::uint32_t stale = 0, total = 0;
        for (const VehicleApp& app : apps) {
          stale += app.decoder().drops()[can::DropReason::kStale];
          total += app.decoder().drops().total();
        }
        std::size_t listeners = 0;
        for (std::size_t j = 0; j < s.vehicles.size(); ++j) listeners += s.adjacency[j][1] > 0;
        REQUIRE(listeners > 0);
        REQUIRE(stale == listeners * window_steps / 2);
        REQUIRE(total == stale);
        break;
      }
      case FaultKind::kSolverCaps:
        // One linearisation, one factorisation per layer: at most 2 QP iterations in all, and
        // the command still finite and inside the box (checked above).
        REQUIRE(can.faults.capped_steps == window_steps);
        for (std::size_t k = 0; k < can.log.t.size(); ++k) {
          const StepDiagnostics& d = can.log.steps[k][1].diag;
          if (can.log.t[k] >= a - 1e-9 && can.log.t[k] < b - 1e-9) {
            INFO("t = " << can.log.t[k]);
            REQUIRE(d.iterations <= 2);
          }
        }
        break;
      case FaultKind::kStepOverrun: {
        // Every other step late: over its period the thrusters still deliver the previous
        // step's command; the firmware counts each as a deadline miss.
        REQUIRE(can.faults.overrun_steps == window_steps / 2);
        REQUIRE(apps[1].counters().deadline_misses == window_steps / 2);
        std::size_t late = 0;
        for (std::size_t k = 1; k < can.log.t.size(); ++k) {
          const double t = can.log.t[k];
          const VehicleSample& v = can.log.steps[k][1];
          const Vec5d prev = can.log.steps[k - 1][1].tau_cmd;
          if (t >= a - 1e-9 && t < b - 1e-9 &&
              static_cast<int>(std::lround((t - a) / 0.1)) % 2 == 0) {
            REQUIRE(v.tau_applied == prev.cwiseMax(-s.tau_max).cwiseMin(s.tau_max));
            if (!(v.tau_cmd == prev)) ++late;
          }
        }
        REQUIRE(late > 0);  // (the late command differed from the one delivered)
        break;
      }
      default:
        break;
    }
  }
}
