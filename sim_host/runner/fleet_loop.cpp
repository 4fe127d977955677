#include "sim_host/runner/fleet_loop.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "firmware/reference/path.hpp"
#include "sim_host/runner/fleet.hpp"

namespace auv::sim {
namespace {

std::uint64_t ticks(double period, double step) {
  return static_cast<std::uint64_t>(std::llround(period / step));
}

// The progress line appears only once the run has taken longer than a second.
class Progress {
 public:
  Progress(bool on, const Scenario& s, const std::string& label)
      : on_(on), s_(s), label_(label), start_(std::chrono::steady_clock::now()) {}
  ~Progress() {
    if (printed_) std::fprintf(stderr, "\r%78s\r", "");
  }
  void update(std::uint64_t k, std::uint64_t total, double t) {
    if (!on_ || (!printed_ && std::chrono::steady_clock::now() - start_ <= std::chrono::seconds(1)))
      return;
    printed_ = true;
    const int percent =
        static_cast<int>(100.0 * static_cast<double>(k) / static_cast<double>(total));
    if (percent == last_percent_) return;
    std::fprintf(stderr, "\r  %s %-12s t = %6.1f / %.0f s  [%3d%%]", label_.c_str(),
                 s_.name.c_str(), t, s_.duration, percent);
    last_percent_ = percent;
  }

 private:
  bool on_;
  const Scenario& s_;
  std::string label_;
  std::chrono::steady_clock::time_point start_;
  bool printed_ = false;
  int last_percent_ = -1;
};

}  // namespace

RunLog run_fleet(const Scenario& s, Transport& transport, const LoopOptions& options,
                 FaultCounts* counts) {
  Fleet fleet(s);
  // A vehicle out of the fleet has a silent interface, as under bus_off.
  std::vector<FaultSpec> all_faults = s.faults;
  for (const FaultSpec& f : absence_faults(s.fleet_events, s.vehicles.size(), s.duration)) {
    all_faults.push_back(f);
  }
  FaultPlan faults(all_faults, s.seed, s.vehicles.size(), s.nav_period, s.control_period);
  transport.set_faults(&faults);
  const std::size_t n = fleet.size();
  const std::uint64_t nav_every = ticks(s.nav_period, s.plant_step);
  const std::uint64_t ctrl_every = ticks(s.control_period, s.plant_step);
  const std::uint64_t total = ticks(s.duration, s.plant_step);
  const ReferencePath ref = reference_path(s);

  RunLog log;
  log.nu_max = s.nu_max;
  log.tau_max = s.tau_max;
  log.z_min = s.z_min;
  log.z_max = s.z_max;
  log.theta_max = s.theta_max;
  log.plant_rate.step = s.plant_step;
  log.t.reserve(total / ctrl_every + 1);
  log.steps.reserve(total / ctrl_every + 1);

  std::vector<Vec5d> tau_hold(n, Vec5d::Zero());
  std::vector<Vec5d> last_cmd(n, Vec5d::Zero());  // each vehicle's previous command
  std::vector<std::uint16_t> caps(n, 0);
  std::vector<StepOutcome> outcome(n);
  Progress progress(options.progress, s, options.label);
  transport.start(ref);
  time_us last_t = 0;
  for (std::uint64_t k = 0; k <= total; ++k) {
    const double t = static_cast<double>(k) * s.plant_step;
    const time_us t_us = micros(t);
    last_t = t_us;
    const bool control = k % ctrl_every == 0;
    if (!s.fleet_events.empty()) fleet.apply_fleet_events(t);
    transport.tick(k, t_us);

    if (k % nav_every == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        const NavSolution sensed = fleet.navigation(i, t_us);
        if (options.drop_nav && options.drop_nav(i, t)) continue;
        NavSolution nav;
        if (!faults.navigation(i, t, sensed, &nav)) continue;
        transport.deliver_nav(i, nav);
      }
      if (!control) transport.nav_done(t_us);
    }

    if (control) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint16_t c = faults.solver_caps(i, t);
        if (c != caps[i]) transport.solver_caps(i, c);
        caps[i] = c;
      }
      std::fill(outcome.begin(), outcome.end(), StepOutcome{});
      transport.control_step(t_us, &outcome);
      std::vector<VehicleSample> row(n);
      const ReferenceSample r = reference_at(ref, static_cast<real_t>(t));
      for (std::size_t i = 0; i < n; ++i) {
        // A step that overran its period: its command reaches the thrusters a period late, so
        // over this period they still deliver the previous step's.
        const bool late = faults.step_overrun(i, t);
        if (late) transport.overrun(i, t_us);
        tau_hold[i] = faults.thrust(i, t, late ? last_cmd[i] : outcome[i].tau_cmd);
        last_cmd[i] = outcome[i].tau_cmd;
        row[i] = fleet.sample(i, t, r, outcome[i].tau_cmd, tau_hold[i], outcome[i].diag);
        // What the vehicle takes as applied is its own command inside the force box (it has no
        // thrust measurement: a thruster fault or a late command is not seen), as the CAN
        // SIL's firmware does.
        transport.applied(i, fleet.plant(i).saturate(outcome[i].tau_cmd));
      }
      log.t.push_back(t);
      log.steps.push_back(std::move(row));
      if (options.on_step) options.on_step(log);
      progress.update(k, total, t);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!fleet.in_fleet(i)) continue;  // stopped out of the mission: not measured
      const PlantState& x = fleet.plant(i).state();
      log.check_plant_step(x.eta, x.nu, tau_hold[i]);
    }
    if (k == total) break;
    fleet.step(t, s.plant_step, tau_hold);
  }
  transport.finish(last_t);
  transport.set_faults(nullptr);
  if (counts != nullptr) *counts = faults.counts();
  return log;
}

}  // namespace auv::sim
