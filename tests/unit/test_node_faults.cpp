// Node faults (node_kill, node_stop): read strictly, refused by the in-process run_sil() (it
// runs no firmware), and honoured by the CAN SIL with the firmware in this process, which
// emulates them the way the firmware processes behave (tests/can/node_faults_sil.sh checks the
// multi-process run against it bit for bit): mission time goes on, the dead vehicle's
// thrusters get zero force, its listeners drop it after neighbour_timeout and take it back when
// it broadcasts again, and the restarted vehicle re-converges.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/compare/compare.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scratch_files.hpp"

using namespace auv;
using namespace auv::sim;
namespace fs = std::filesystem;

namespace {

const std::string kPaper = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

std::string paper_with(const std::string& faults) {
  std::ifstream in(kPaper);
  std::stringstream ss;
  ss << in.rdbuf() << "\n" << faults;
  const fs::path p = auv::test::scratch_file("node_faults.toml");
  std::ofstream(p) << ss.str();
  return p.string();
}

std::string load_error(const std::string& faults) {
  try {
    load_scenario(paper_with(faults));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

FaultSpec node_fault(FaultKind k, std::size_t vehicle, double start, double end) {
  FaultSpec f;
  f.kind = k;
  f.vehicle = vehicle;
  f.start = start;
  f.end = end;
  return f;
}

Scenario short_paper(std::vector<FaultSpec> faults) {
  Scenario s = load_scenario(kPaper);
  s.scheme = "hierarchical_dlmpc";
  s.duration = 20.0;
  s.faults = std::move(faults);
  validate_scenario(s);
  return s;
}

// Every command finite and inside the force box (counted per step, vehicle and axis).
void require_commands_sane(const RunLog& log) {
  std::size_t nan = 0, over = 0;
  for (const auto& row : log.steps) {
    for (const VehicleSample& v : row) {
      for (int a = 0; a < 5; ++a) {
        if (!std::isfinite(v.tau_cmd[a])) ++nan;
        if (std::fabs(v.tau_cmd[a]) > log.tau_max[a] * (1 + 1e-12)) ++over;
      }
    }
  }
  REQUIRE(nan == 0);
  REQUIRE(over == 0);
}

// The first time in [from, to) at which vehicle i's status has neighbour bit `bit` as `set`.
double first_lost(const CanSilResult& r, std::size_t i, int bit, bool set, double from, double to) {
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    if (r.log.t[k] < from - 1e-9 || r.log.t[k] >= to - 1e-9) continue;
    if (((r.status[k][i].neighbours_lost >> bit) & 1) == (set ? 1 : 0)) return r.log.t[k];
  }
  return -1;
}

// Seconds after `after` from which vehicle i's position error stays within 0.1 m + 10 % of
// the fault-free run's (the campaign's re-convergence criterion, docs/faults.md); < 0: never.
double reconverged_after(const RunLog& faulty, const RunLog& clean, std::size_t i, double after) {
  std::size_t since = faulty.t.size();
  for (std::size_t k = faulty.t.size(); k-- > 0;) {
    if (faulty.t[k] < after - 1e-9) break;
    const double e = faulty.steps[k][i].position_error;
    const double e0 = clean.steps[k][i].position_error;
    if (!(std::fabs(e - e0) <= 0.1 + 0.1 * e0)) break;
    since = k;
  }
  return since < faulty.t.size() ? faulty.t[since] - after : -1;
}

}  // namespace

TEST_CASE("[[faults]]: node_kill and node_stop are read, grace checked") {
  const Scenario s = load_scenario(paper_with(R"(
[[faults]]
kind = "node_kill"
vehicle = 2
start = 5
end = 10

[[faults]]
kind = "node_stop"
vehicle = 3
start = 12
end = 15
grace = 0.5
)"));
  REQUIRE(s.faults.size() == 2);
  REQUIRE(s.faults[0].kind == FaultKind::kNodeKill);
  REQUIRE(s.faults[1].kind == FaultKind::kNodeStop);
  REQUIRE(s.faults[1].grace == 0.5);
  REQUIRE_THAT(load_error("[[faults]]\nkind = \"node_stop\"\nvehicle = 1\nstart = 1\nend = 2\n"
                          "grace = 0\n"),
               Catch::Contains("field 'faults[0].grace': expected a time > 0 s"));
  REQUIRE_THAT(load_error("[[faults]]\nkind = \"node_kill\"\nvehicle = 1\nstart = 1\nend = 2\n"
                          "grace = 1\n"),
               Catch::Contains("field 'faults[0].grace': unknown field (not valid for kind "
                               "\"node_kill\")"));
}

TEST_CASE("FaultPlan: a node's state under node_kill and node_stop") {
  FaultSpec stop = node_fault(FaultKind::kNodeStop, 2, 12.0, 15.0);
  stop.grace = 1.0;
  const FaultPlan p({node_fault(FaultKind::kNodeKill, 1, 5.0, 10.0), stop}, 1, 4, 0.02, 0.1);
  REQUIRE(p.has_node_faults());
  REQUIRE(p.node(1, 4.9) == NodeState::kRunning);
  REQUIRE(p.node(1, 5.0) == NodeState::kKilled);
  REQUIRE(p.node(1, 9.9) == NodeState::kKilled);
  REQUIRE(p.node(1, 10.0) == NodeState::kRunning);
  REQUIRE(p.node(2, 12.0) == NodeState::kStopped);
  REQUIRE(p.node(2, 12.9) == NodeState::kStopped);
  REQUIRE(p.node(2, 13.0) == NodeState::kKilled);  // the watchdog, grace after the stop
  REQUIRE(p.node(2, 15.0) == NodeState::kRunning);
  REQUIRE(p.node(0, 13.0) == NodeState::kRunning);
  REQUIRE_FALSE(FaultPlan({}, 1, 4, 0.02, 0.1).has_node_faults());
}

TEST_CASE("run_sil refuses a node fault, naming the field") {
  const Scenario s = short_paper({node_fault(FaultKind::kNavDropout, 0, 1.0, 2.0),
                                  node_fault(FaultKind::kNodeKill, 1, 5.0, 10.0)});
  REQUIRE_THROWS_WITH(run_sil(s), Catch::Contains("field 'faults[1].kind': \"node_kill\"") &&
                                      Catch::Contains("auv_can_sil"));
}

TEST_CASE(
    "auv_sil compare refuses a node fault: exit 2, the file and field named, nothing written") {
  const std::string path =
      paper_with("[[faults]]\nkind = \"node_stop\"\nvehicle = 3\nstart = 1\nend = 2\n");
  CompareOptions o;
  o.scenario_path = path;
  o.out_root = auv::test::scratch_file("node_faults_out").string();
  o.plots = false;
  o.quiet = true;
  fs::remove_all(o.out_root);
  std::ostringstream out, err;
  REQUIRE(run_compare(o, out, err) == 2);
  REQUIRE_THAT(err.str(), Catch::Contains(path + ": field 'faults[0].kind': \"node_stop\""));
  REQUIRE_FALSE(fs::exists(o.out_root));
}

TEST_CASE("CAN SIL: a vehicle killed and restarted, neighbours drop it and take it back") {
  const double kill = 4.0, back = 8.0;
  const Scenario clean = short_paper({});
  const Scenario s = short_paper({node_fault(FaultKind::kNodeKill, 1, kill, back)});
  const CanSilResult r0 = run_can_sil_inprocess(clean, CanSilOptions{});
  const CanSilResult r = run_can_sil_inprocess(s, CanSilOptions{});
  const double h = s.control_period;

  // Mission time reached the end; every command sane.
  REQUIRE(r.log.t.size() == r0.log.t.size());
  REQUIRE(r.log.t.back() == Approx(s.duration));
  require_commands_sane(r.log);
  REQUIRE(r.nodes.kills == 1);
  REQUIRE(r.nodes.restarts == 1);
  REQUIRE(r.nodes.deaths == 0);
  // No command from the dead firmware: zero force, one step per control period of the window.
  const auto window_steps = static_cast<std::uint64_t>(std::llround((back - kill) / h));
  REQUIRE(r.nodes.missed_commands == window_steps);
  for (std::size_t k = 0; k < r.log.t.size(); ++k) {
    const bool down = r.log.t[k] >= kill - 1e-9 && r.log.t[k] < back - 1e-9;
    REQUIRE((r.node[k][1] == static_cast<std::uint8_t>(NodeState::kKilled)) == down);
    if (down) REQUIRE(r.log.steps[k][1].tau_cmd.isZero(0.0));
  }

  // Vehicle 3 listens to vehicle 2 only (paper adjacency): it drops it once its last broadcast
  // (received at kill - h) is older than neighbour_timeout (0.5 s), i.e. at the first step
  // after kill - h + 0.5 s, and takes it back at the step after its first broadcast: the
  // restarted firmware broadcasts once it is in run mode again, the first step after its
  // first navigation sample (back + one nav period) plus recovery_hold (0.5 s).
  const double lost = first_lost(r, 2, 0, true, kill, back);
  INFO("neighbour lost at " << lost);
  REQUIRE(lost == Approx(kill - h + 0.5 + h).margin(1e-6));
  REQUIRE(first_lost(r, 2, 0, true, 0.0, kill) < 0);  // not before
  const double rejoined = first_lost(r, 2, 0, false, back, s.duration);
  INFO("neighbour back at " << rejoined);
  REQUIRE(rejoined >= back);
  REQUIRE(rejoined <= back + 0.5 + 3 * h + 1e-6);
  REQUIRE(first_lost(r, 2, 0, true, rejoined, s.duration) < 0);  // stays back
  REQUIRE(r.status.back()[2].mode == VehicleMode::kRun);

  // The restarted vehicle starts from its vehicle file: safe until its navigation is fresh,
  // back in run after recovery_hold, then converges again like a vehicle at the start of a
  // run. Its offset at the restart (4 s adrift without thrust) is smaller than the initial
  // one, so the bound is the fault-free run's own convergence time of that vehicle (12.8 s on
  // the paper scenario; docs/can_sil.md gives the measured figure).
  const std::size_t k_back = static_cast<std::size_t>(std::llround(back / h));
  INFO("offset at restart " << r.log.steps[k_back][1].position_error << " m, initial "
                            << r.log.steps[0][1].position_error << " m");
  REQUIRE(r.log.steps[k_back][1].position_error < r.log.steps[0][1].position_error);
  const double t_conv = summarize(r0.log).vehicle_convergence_time[1];
  const double rc = reconverged_after(r.log, r0.log, 1, back);
  INFO("vehicle 2 re-converged " << rc << " s after its restart; fault-free convergence " << t_conv
                                 << " s");
  REQUIRE(t_conv > 0);
  REQUIRE(rc >= 0);
  REQUIRE(rc <= t_conv);
  REQUIRE(r.status.back()[1].mode == VehicleMode::kRun);
}

TEST_CASE("CAN SIL: a vehicle stopped within grace continues, beyond grace it is killed") {
  FaultSpec brief = node_fault(FaultKind::kNodeStop, 2, 6.0, 6.5);
  FaultSpec hung = node_fault(FaultKind::kNodeStop, 3, 10.0, 14.0);
  brief.grace = hung.grace = 1.0;
  const Scenario s = short_paper({brief, hung});
  const CanSilResult r = run_can_sil_inprocess(s, CanSilOptions{});
  require_commands_sane(r.log);
  REQUIRE(r.log.t.back() == Approx(s.duration));
  REQUIRE(r.nodes.stops == 2);
  REQUIRE(r.nodes.resumes == 1);
  REQUIRE(r.nodes.watchdog_kills == 1);
  REQUIRE(r.nodes.restarts == 1);
  REQUIRE(r.nodes.kills == 0);
  REQUIRE(r.nodes.deaths == 0);
  // 5 steps stopped (vehicle 3), 40 stopped or dead (vehicle 4).
  REQUIRE(r.nodes.missed_commands == 45);
  bool killed_at_grace = false;
  for (const NodeEvent& e : r.node_events) {
    if (e.vehicle == 3 && e.what.find("watchdog") != std::string::npos) {
      killed_at_grace = std::fabs(e.t - (hung.start + hung.grace)) < 1e-6;
    }
  }
  REQUIRE(killed_at_grace);
  // Both are running again at the end, in run mode.
  REQUIRE(r.node.back()[2] == static_cast<std::uint8_t>(NodeState::kRunning));
  REQUIRE(r.node.back()[3] == static_cast<std::uint8_t>(NodeState::kRunning));
  REQUIRE(r.status.back()[2].mode == VehicleMode::kRun);
  REQUIRE(r.status.back()[3].mode == VehicleMode::kRun);
}
