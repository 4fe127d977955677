// The scenario's faults as the fleet loop applies them (sim_host/runner/fleet_loop.cpp). Every
// decision is a pure function of (fault, vehicle, time, seed): the same table gives the same
// faults on every transport and on every replay, and the plant's noise streams are untouched
// (a withheld or altered navigation sample is still drawn).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "firmware/msg/messages.hpp"
#include "sim_host/faults/fault_spec.hpp"

namespace auv::sim {

// What the faults did, for the campaign table.
struct FaultCounts {
  std::uint64_t nav_withheld = 0;
  std::uint64_t nav_altered = 0;
  std::uint64_t broadcasts_lost = 0;
  std::uint64_t broadcasts_delayed = 0;
  std::uint64_t broadcasts_duplicated = 0;
  std::uint64_t commands_lost = 0;  // bus off: the command never reached the thrusters
  std::uint64_t thruster_steps = 0;
  std::uint64_t broadcasts_reordered = 0;  // held back until after the next broadcast
  std::uint64_t capped_steps = 0;          // control steps with the solver caps forced
  std::uint64_t overrun_steps = 0;         // control steps whose command came a period late
};

// What a node fault makes of vehicle i's firmware at a control instant.
enum class NodeState : std::uint8_t {
  kRunning,  // steps on the simulator's TimeSync as usual
  kStopped,  // SIGSTOP: receives (its queue fills) but computes and sends nothing
  kKilled,   // not running: receives nothing; restarted from its vehicle file when it ends
};

class FaultPlan {
 public:
  using Vec5 = Eigen::Matrix<double, 5, 1>;

  FaultPlan(const std::vector<FaultSpec>& faults, std::uint64_t seed, std::size_t vehicles,
            double nav_period, double control_period);

  bool empty() const { return faults_.empty(); }
  // The end of the last fault window (0 without faults).
  double last_end() const;

  // Vehicle i's navigation sample at t as the sensor produced it: false if nothing reaches the
  // vehicle this period, else *out is what it receives. Call once per vehicle and period.
  bool navigation(std::size_t i, double t, const NavSolution& sample, NavSolution* out);

  // The trajectory broadcast vehicle i makes at control time t: delivered `copies` times
  // (0: lost), `delay` control periods later than usual.
  struct BroadcastFate {
    int copies = 1;
    std::uint32_t delay = 0;
    // broadcast_reorder: held back and sent right after the vehicle's next broadcast that is
    // not held back itself (so a receiver gets the newer plan first).
    bool after_next = false;
  };
  BroadcastFate broadcast(std::size_t i, double t);
  // The same decision, not counted (for a transport that asks once per frame).
  BroadcastFate peek_broadcast(std::size_t i, double t) const;

  // The vehicle's interface is silent at t (no navigation in, no broadcast or command out).
  bool bus_off(std::size_t i, double t) const;

  // The force vehicle i's thrusters deliver at t for the command tau, and whether its command
  // reaches them at all (bus off: zero force, the thruster controller's command timeout).
  Vec5 thrust(std::size_t i, double t, const Vec5& tau);

  // The iteration caps forced on vehicle i's MPC layers at control time t (0: none), counted.
  std::uint16_t solver_caps(std::size_t i, double t);
  // Vehicle i's step at control time t ends after its period (its command comes late), counted.
  bool step_overrun(std::size_t i, double t);

  const FaultCounts& counts() const { return counts_; }

  // Vehicle i's firmware at t under the node faults (node_kill, node_stop); only a transport
  // that runs the vehicle firmware (the CAN SIL) can honour them.
  NodeState node(std::size_t i, double t) const;
  bool has_node_faults() const;

 private:
  std::vector<FaultSpec> faults_;
  std::uint64_t seed_;
  double nav_period_;
  double control_period_;
  // Per vehicle: the recent true samples (nav_delay) and the frozen one (nav_frozen).
  std::vector<std::deque<NavSolution>> history_;
  std::vector<bool> frozen_valid_;
  std::vector<NavSolution> frozen_;
  FaultCounts counts_;
};

}  // namespace auv::sim
