// The fault campaign: each fault class of [[faults]] on one vehicle of a scenario, under each
// scheme, through the CAN SIL with the vehicle firmware in this process (the mode machine, the
// decoders and their drop counters are the product's), measured against the fault-free run.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sim_host/faults/fault_spec.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

struct CampaignOptions {
  double duration = 90.0;     // s of each run
  double fault_start = 40.0;  // s, window of every fault
  double fault_end = 50.0;
  std::size_t vehicle = 1;  // 0-based: the faulted vehicle
  std::vector<std::string> schemes = {"hierarchical_dlmpc", "conventional_dlmpc", "astasmc"};
  std::vector<FaultKind> kinds;  // empty: every kind
};

struct CampaignRow {
  std::string scheme;
  std::string fault;
  std::uint64_t nan_commands = 0;              // (step, vehicle) with a non-finite command
  std::uint64_t force_violations = 0;          // (step, vehicle, axis) with |tau| > tau_max
  double velocity_outside_s = 0;               // vehicle-seconds with some |nu| > nu_max
  double state_outside_s = 0;                  // vehicle-seconds outside the depth/pitch box
  std::uint64_t mode_changes = 0;              // status mode transitions, all vehicles
  std::uint64_t fallback_steps = 0;            // status in fallback
  std::uint64_t safe_steps = 0;                // status in safe
  double reconverge_s = -1;                    // after the window's end; < 0: not by the end
  std::map<std::string, std::uint64_t> drops;  // firmware decoders' drops by reason
  std::uint64_t injected = 0;                  // samples / broadcasts / steps the fault touched
  std::uint64_t capped_solves = 0;    // (step, vehicle) whose status says an MPC layer hit a cap
  std::uint64_t deadline_misses = 0;  // the firmware's deadline_misses counters, all vehicles
};

// The default fault of each kind (the parameters the campaign uses) on vehicle v in [a, b).
FaultSpec campaign_fault(FaultKind k, std::size_t v, double a, double b);

std::vector<CampaignRow> run_campaign(const Scenario& base, const CampaignOptions& options,
                                      bool progress);

// The campaign table in markdown.
std::string campaign_markdown(const std::vector<CampaignRow>& rows);

}  // namespace auv::sim
