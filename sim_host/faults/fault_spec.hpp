// One injected fault of a scenario's [[faults]] list (docs/scenario.md, "Faults"): what goes
// wrong, on which vehicle, for which window of mission time, and how much. The fleet loop
// (sim_host/runner/fleet_loop.cpp) applies it through FaultPlan, so every transport (the
// in-process controllers, the CAN SIL) sees the same faults.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>

namespace auv::sim {

enum class FaultKind : std::uint8_t {
  kNavDropout,          // no navigation samples
  kNavFrozen,           // the sample of the window's start repeated (its stamp advancing)
  kNavNan,              // every component NaN
  kNavJump,             // eta + magnitude on one sample in every `every` (outliers)
  kNavBias,             // eta + magnitude on every sample
  kNavDelay,            // each sample delivered `steps` navigation periods late (stamp kept)
  kBroadcastLoss,       // trajectory broadcasts lost: a burst of `burst` starts w.p. probability
  kBroadcastDelay,      // each broadcast delivered `steps` control periods late
  kBroadcastDuplicate,  // each broadcast delivered twice
  kThrusterStuck,       // axis `axis` delivers `value` (N or N.m) whatever is commanded
  kThrusterWeak,        // axis `axis` delivers `scale` x the command
  kBusOff,              // the vehicle's interface is silent: no navigation in, nothing out
  kBroadcastReorder,    // broadcasts out of order: every other one goes out after the next
  kSolverCaps,          // the MPC layers' iteration caps forced to `iterations`
  kStepOverrun,         // one step in `every` ends after its period: its command comes late
  kNodeKill,            // the vehicle's firmware is killed at start and restarted at end
  kNodeStop,            // the firmware is stopped (SIGSTOP) at start and continued at end, or
                        // killed by the watchdog `grace` s after start and restarted at end
};

inline constexpr const char* kFaultKindNames =
    "nav_dropout, nav_frozen, nav_nan, nav_jump, nav_bias, nav_delay, broadcast_loss, "
    "broadcast_delay, broadcast_duplicate, thruster_stuck, thruster_weak, bus_off, "
    "broadcast_reorder, solver_caps, step_overrun, node_kill, node_stop";

const char* fault_kind_name(FaultKind k);
bool parse_fault_kind(const std::string& name, FaultKind* out);

struct FaultSpec {
  FaultKind kind = FaultKind::kNavDropout;
  std::size_t vehicle = 0;  // 0-based
  double start = 0;         // s, the fault holds for start <= t < end
  double end = 0;
  Eigen::Matrix<double, 5, 1> magnitude = Eigen::Matrix<double, 5, 1>::Zero();  // jump, bias
  std::uint32_t every = 1;   // nav_jump: one sample in `every`; step_overrun: one step in `every`
  std::uint32_t steps = 1;   // nav_delay (navigation periods), broadcast_delay (control periods)
  double probability = 1.0;  // broadcast_loss: per control step, a burst starts
  std::uint32_t burst = 1;   // broadcast_loss: consecutive broadcasts lost per burst
  int axis = 0;              // thruster faults: 0..4 = X Y Z M N
  double value = 0;          // thruster_stuck
  double scale = 1;          // thruster_weak
  std::uint16_t iterations = 1;  // solver_caps: outer and inner caps of both MPC layers
  double grace = 1.0;            // node_stop: s stopped after which the watchdog kills the firmware

  bool active(double t) const { return t >= start - 1e-9 && t < end - 1e-9; }
};

}  // namespace auv::sim
