// The simulated fleet of one scenario: the true plants, their navigation sensors (with the
// scenario's noise, one seeded stream per vehicle) and the formation reference the samples
// are measured against. Only the simulator sees this; a vehicle sees its navigation samples.
#pragma once

#include <cstddef>
#include <vector>

#include "firmware/reference/path.hpp"
#include "sim_host/plant/plant.hpp"
#include "sim_host/runner/rng.hpp"
#include "sim_host/runner/run_log.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// The scenario's reference helix in the firmware's scalar type (what the leader broadcasts).
HelixParams helix_params(const Scenario& s);
// The scenario's reference path: its [path] route if it has one, else the helix.
ReferencePath reference_path(const Scenario& s);
// Vehicle i's offset d_ir at t, formation changes blended in (what the log's slot uses).
Vec5d slot_offset(const Scenario& s, std::size_t i, double t);

// The true plant of vehicle i (nominal scaled by the plant factors and the seeded random
// uncertainty).
PlantSpec plant_spec(const Scenario& s, std::size_t i);

class Fleet {
 public:
  explicit Fleet(const Scenario& s);

  std::size_t size() const { return plants_.size(); }
  const Plant& plant(std::size_t i) const { return plants_[i]; }

  // Vehicle i's navigation sample at t: its true state plus the sensor noise (draws from the
  // vehicle's noise stream, so call it once per sample), heading wrapped to (-pi, pi].
  NavSolution navigation(std::size_t i, time_us t);

  // The record of vehicle i at control time t (s) for the command it produced and the force
  // its thrusters were asked to deliver (the command itself unless a fault intervenes).
  VehicleSample sample(std::size_t i, double t, const ReferenceSample& r, const Vec5d& tau_cmd,
                       const Vec5d& tau_delivered, const StepDiagnostics& diag) const;

  // Advances every plant in the fleet by dt with its held command; a vehicle out of the fleet
  // ([[fleet_event]]) stays where it stopped.
  void step(double t, double dt, const std::vector<Vec5d>& tau_hold);

  // Applies the fleet events at t: a vehicle that has left is stopped where it is (zero
  // velocity), one that joins enters at its stated pose (or where it is) at rest. Call once per
  // plant step before sampling.
  void apply_fleet_events(double t);
  bool in_fleet(std::size_t i) const { return present_[i]; }

 private:
  const Scenario& s_;
  Model5d nominal_;
  std::vector<Plant> plants_;
  std::vector<Rng> nav_rng_;
  std::vector<bool> present_;
};

}  // namespace auv::sim
