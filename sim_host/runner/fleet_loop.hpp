// The one lockstep SIL loop. The simulator owns the clock: it steps the true plants, samples
// each vehicle's navigation, and at every control instant lets every vehicle compute on the
// same information and applies the commands. How a vehicle gets its messages and how its
// command comes back is the Transport: the controllers in this process (sil_runner.hpp) or the
// vehicle firmware over a CAN bus (can_sil_runner.hpp). Because the loop, the noise streams
// and the order of events are shared, the two give the same run bit for bit whenever the
// transport delivers the values unchanged.
//
// Order of events at plant tick k (time t):
//   transport.tick(k, t)
//   every nav period:  transport.deliver_nav(i, sample) for each vehicle (unless dropped or
//                      withheld by a fault; a fault may alter the sample),
//                      then transport.nav_done(t) if t is not a control instant
//   every control period: transport.control_step(t, commands); the thruster faults turn each
//                      command into the force delivered; record; transport.applied(i, ..)
//   plant step with the held (delivered) forces
// and transport.start() before the first tick, transport.finish() after the last.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "firmware/control/formation_controller.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "sim_host/faults/fault_plan.hpp"
#include "sim_host/runner/run_log.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// What vehicle i produced at one control instant.
struct StepOutcome {
  Vec5d tau_cmd = Vec5d::Zero();  // commanded force (zero: no command, thrusters idle)
  StepDiagnostics diag{};         // what the controller reported, where the transport sees it
};

class Transport {
 public:
  virtual ~Transport() = default;
  // The scenario's faults, set by run_fleet before start(): a transport asks it what becomes of
  // each vehicle's trajectory broadcast (FaultPlan::broadcast), so every transport loses, delays
  // and duplicates the same broadcasts. Navigation, command and thruster faults are the loop's.
  void set_faults(FaultPlan* faults) { faults_ = faults; }
  // Before the first tick: the start-up exchange (e.g. the leader's reference over CAN).
  virtual void start(const ReferencePath& reference) = 0;
  // At the start of every plant tick, before the navigation samples.
  virtual void tick(std::uint64_t /*k*/, time_us /*t*/) {}
  virtual void deliver_nav(std::size_t vehicle, const NavSolution& nav) = 0;
  // After a tick's navigation samples when that tick is not a control instant.
  virtual void nav_done(time_us /*t*/) {}
  // Every vehicle steps at t on what it has received; out->size() is the fleet size.
  virtual void control_step(time_us t, std::vector<StepOutcome>* out) = 0;
  // The force vehicle i's actuators produced from its command (after saturation).
  virtual void applied(std::size_t /*vehicle*/, const Vec5d& /*tau_applied*/) {}
  // After the last tick (t: its time).
  virtual void finish(time_us /*t*/) {}

 protected:
  FaultPlan* faults_ = nullptr;  // never null during run_fleet
};

struct LoopOptions {
  bool progress = false;      // progress line on stderr once the run takes over a second
  std::string label = "SIL";  // shown in the progress line
  // Called after every control step, e.g. for a live check; may be empty.
  std::function<void(const RunLog&)> on_step;
  // Fault injection (tests): return true to withhold vehicle i's navigation sample at t (s).
  // The sample is still drawn, so the noise streams stay aligned.
  std::function<bool(std::size_t vehicle, double t)> drop_nav;
};

// Runs the scenario's fleet over the transport, with the scenario's faults (s.faults). If
// counts is not null it receives what the faults did.
RunLog run_fleet(const Scenario& s, Transport& transport, const LoopOptions& options = {},
                 FaultCounts* counts = nullptr);

}  // namespace auv::sim
