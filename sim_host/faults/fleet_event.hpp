// Fleet changes of a scenario ([[fleet_event]], docs/scenario.md): a vehicle lost at a time (it
// stops broadcasting and leaves the formation: the simulator stops it where it is and takes it
// out of the metrics) and one joining at a time at a stated pose (a late joiner, or a lost one
// rejoining). While a vehicle is out its interface is silent, as a bus_off fault makes it, so
// every transport and its neighbours see the same fleet: they drop it after their
// neighbour_timeout and take it back on its first broadcast.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "sim_host/faults/fault_spec.hpp"

namespace auv::sim {

enum class FleetEventKind : unsigned char { kLost, kJoins };

struct FleetEvent {
  FleetEventKind kind = FleetEventKind::kLost;
  std::size_t vehicle = 0;  // 0-based
  double at = 0;            // s
  bool has_pose = false;    // joins: pose given (else the vehicle enters where it is)
  Eigen::Matrix<double, 5, 1> pose = Eigen::Matrix<double, 5, 1>::Zero();  // eta at entry
};

// Vehicle i is in the fleet at t: not after a "lost" without a later "joins", not before its
// first "joins" if that is its first event (a late joiner). Events are validated in time order
// per vehicle (read_fleet_events).
inline bool in_fleet(const std::vector<FleetEvent>& events, std::size_t i, double t) {
  bool present = true;
  bool first = true;
  for (const FleetEvent& e : events) {
    if (e.vehicle != i) continue;
    if (first && e.kind == FleetEventKind::kJoins) present = false;
    first = false;
    if (t >= e.at - 1e-9) present = e.kind == FleetEventKind::kJoins;
  }
  return present;
}

// The windows in which each vehicle is out, as bus_off faults (what its interface does then).
inline std::vector<FaultSpec> absence_faults(const std::vector<FleetEvent>& events,
                                             std::size_t vehicles, double duration) {
  std::vector<FaultSpec> out;
  for (std::size_t i = 0; i < vehicles; ++i) {
    bool out_now = false;
    double since = 0;
    bool first = true;
    for (const FleetEvent& e : events) {
      if (e.vehicle != i) continue;
      if (first && e.kind == FleetEventKind::kJoins) out_now = true;  // out from t = 0
      first = false;
      if (e.kind == FleetEventKind::kLost && !out_now) {
        out_now = true;
        since = e.at;
      } else if (e.kind == FleetEventKind::kJoins && out_now) {
        FaultSpec f;
        f.kind = FaultKind::kBusOff;
        f.vehicle = i;
        f.start = since;
        f.end = e.at;
        if (f.end > f.start) out.push_back(f);
        out_now = false;
      }
    }
    if (out_now) {
      FaultSpec f;
      f.kind = FaultKind::kBusOff;
      f.vehicle = i;
      f.start = since;
      f.end = duration + 1.0;
      out.push_back(f);
    }
  }
  return out;
}

}  // namespace auv::sim
