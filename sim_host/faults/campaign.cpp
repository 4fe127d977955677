#include "sim_host/faults/campaign.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "sim_host/can_sil/can_sil_runner.hpp"

namespace auv::sim {

FaultSpec campaign_fault(FaultKind k, std::size_t v, double a, double b) {
  FaultSpec f;
  f.kind = k;
  f.vehicle = v;
  f.start = a;
  f.end = b;
  switch (k) {
    case FaultKind::kNavJump:
      f.magnitude << 5.0, -5.0, 2.0, 0.0, 0.5;  // a 7.3 m, 29 deg outlier
      f.every = 10;                             // every 0.2 s
      break;
    case FaultKind::kNavBias:
      f.magnitude << 1.0, 1.0, 0.5, 0.0, 0.05;
      break;
    case FaultKind::kNavDelay:
      f.steps = 10;  // 0.2 s
      break;
    case FaultKind::kBroadcastLoss:
      f.probability = 0.3;
      f.burst = 3;
      break;
    case FaultKind::kBroadcastDelay:
      f.steps = 3;
      break;
    case FaultKind::kThrusterStuck:
      f.axis = 0;
      f.value = 0.0;  // surge thruster dead
      break;
    case FaultKind::kThrusterWeak:
      f.axis = 4;
      f.scale = 0.3;  // yaw at 30 %
      break;
    case FaultKind::kSolverCaps:
      f.iterations = 1;  // one linearisation, one Riccati factorisation per layer and step
      break;
    case FaultKind::kStepOverrun:
      f.every = 2;  // every other step late
      break;
    case FaultKind::kNodeStop:
      f.grace = 20.0;  // longer than the window: continued (SIGCONT) at its end, no kill
      break;
    default:
      break;
  }
  return f;
}

namespace {

struct Measured {
  CanSilResult r;
  std::vector<VehicleApp> apps;
};

Measured run_one(const Scenario& s) {
  Measured m;
  InProcessHooks hooks;
  hooks.apps_out = &m.apps;
  m.r = run_can_sil_inprocess(s, CanSilOptions{}, hooks);
  return m;
}

std::uint64_t injected(const FaultCounts& c) {
  return c.nav_withheld + c.nav_altered + c.broadcasts_lost + c.broadcasts_delayed +
         c.broadcasts_duplicated + c.commands_lost + c.thruster_steps + c.broadcasts_reordered +
         c.capped_steps + c.overrun_steps;
}

CampaignRow measure(const Scenario& s, const Measured& m, const Measured& base, std::size_t vehicle,
                    double fault_end) {
  CampaignRow row;
  const RunLog& log = m.r.log;
  const double h = s.control_period;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    for (std::size_t i = 0; i < log.steps[k].size(); ++i) {
      const VehicleSample& v = log.steps[k][i];
      bool finite = true, vel_out = false;
      for (int a = 0; a < 5; ++a) {
        if (!std::isfinite(v.tau_cmd[a])) finite = false;
        if (std::fabs(v.tau_cmd[a]) > log.tau_max[a] * (1 + 1e-12)) ++row.force_violations;
        if (std::fabs(v.nu[a]) > log.nu_max[a]) vel_out = true;
      }
      if (!finite) ++row.nan_commands;
      if (vel_out) row.velocity_outside_s += h;
      if (v.eta[2] < log.z_min || v.eta[2] > log.z_max || std::fabs(v.eta[3]) > log.theta_max)
        row.state_outside_s += h;
      const ControllerStatusMsg& st = m.r.status[k][i];
      if (st.mode == VehicleMode::kFallback) ++row.fallback_steps;
      if (st.mode == VehicleMode::kSafe) ++row.safe_steps;
      if (k > 0 && st.mode != m.r.status[k - 1][i].mode) ++row.mode_changes;
      // solver_status: the layer's SolverStatus (scheme (b)), position | velocity << 4 (a).
      const auto cap = static_cast<std::uint8_t>(SolverStatus::kIterationCap);
      const bool mpc = st.scheme == static_cast<std::uint8_t>(Scheme::kHierarchicalDlmpc) ||
                       st.scheme == static_cast<std::uint8_t>(Scheme::kConventionalDlmpc);
      if (mpc && st.mode == VehicleMode::kRun &&
          ((st.solver_status & 0x0F) == cap || (st.solver_status >> 4) == cap))
        ++row.capped_solves;
    }
  }
  // Re-converged: from the first instant after the window from which the faulted vehicle's
  // position error stays within 0.1 m + 10 % of the fault-free run's to the end.
  std::size_t since = log.t.size();
  for (std::size_t k = log.t.size(); k-- > 0;) {
    if (log.t[k] < fault_end - 1e-9) break;
    const double e = log.steps[k][vehicle].position_error;
    const double e0 = base.r.log.steps[k][vehicle].position_error;
    if (!(std::fabs(e - e0) <= 0.1 + 0.1 * e0)) break;
    since = k;
  }
  if (since < log.t.size()) row.reconverge_s = log.t[since] - fault_end;
  for (const VehicleApp& a : m.apps) {
    row.deadline_misses += a.counters().deadline_misses;
    for (std::size_t r = 0; r < static_cast<std::size_t>(can::DropReason::kCount); ++r) {
      const auto reason = static_cast<can::DropReason>(r);
      const std::uint32_t n = a.decoder().drops()[reason];
      if (n > 0) row.drops[can::drop_reason_name(reason)] += n;
    }
  }
  row.injected = injected(m.r.faults) + m.r.nodes.missed_commands;
  return row;
}

}  // namespace

std::vector<CampaignRow> run_campaign(const Scenario& base_in, const CampaignOptions& o,
                                      bool progress) {
  std::vector<FaultKind> kinds = o.kinds;
  if (kinds.empty()) {
    for (int k = 0; k <= static_cast<int>(FaultKind::kNodeStop); ++k)
      kinds.push_back(static_cast<FaultKind>(k));
  }
  std::vector<CampaignRow> rows;
  for (const std::string& scheme : o.schemes) {
    Scenario s = base_in;
    s.scheme = scheme;
    s.duration = o.duration;
    s.faults.clear();
    validate_scenario(s);
    if (progress) std::fprintf(stderr, "  %s: fault-free\n", scheme.c_str());
    const Measured base = run_one(s);
    CampaignRow none = measure(s, base, base, o.vehicle, o.fault_end);
    none.scheme = scheme;
    none.fault = "none";
    none.reconverge_s = 0;
    rows.push_back(none);
    for (FaultKind k : kinds) {
      Scenario f = s;
      f.faults = {campaign_fault(k, o.vehicle, o.fault_start, o.fault_end)};
      if (progress) std::fprintf(stderr, "  %s: %s\n", scheme.c_str(), fault_kind_name(k));
      const Measured m = run_one(f);
      CampaignRow row = measure(f, m, base, o.vehicle, o.fault_end);
      row.scheme = scheme;
      row.fault = fault_kind_name(k);
      rows.push_back(row);
    }
  }
  return rows;
}

std::string campaign_markdown(const std::vector<CampaignRow>& rows) {
  std::ostringstream o;
  o << "| scheme | fault | injected | NaN cmds | force viol. | vel. outside (s) | state outside "
       "(s) "
       "| mode changes | fallback / safe steps | re-converged after (s) | frames dropped by reason "
       "| capped solves | deadline misses "
       "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const CampaignRow& r : rows) {
    std::string drops;
    for (const auto& [reason, n] : r.drops) {
      drops += (drops.empty() ? "" : ", ") + reason + " " + std::to_string(n);
    }
    if (drops.empty()) drops = "0";
    char rec[32];
    if (r.reconverge_s >= 0)
      std::snprintf(rec, sizeof rec, "%.1f", r.reconverge_s);
    else
      std::snprintf(rec, sizeof rec, "not by the end");
    char vel[32], st[32];
    std::snprintf(vel, sizeof vel, "%.1f", r.velocity_outside_s);
    std::snprintf(st, sizeof st, "%.1f", r.state_outside_s);
    o << "| " << r.scheme << " | " << r.fault << " | " << r.injected << " | " << r.nan_commands
      << " | " << r.force_violations << " | " << vel << " | " << st << " | " << r.mode_changes
      << " | " << r.fallback_steps << " / " << r.safe_steps << " | " << rec << " | " << drops
      << " | " << r.capped_solves << " | " << r.deadline_misses << " |\n";
  }
  return o.str();
}

}  // namespace auv::sim
