#include "firmware/baremetal/replay_config.hpp"

#include "firmware/control/paper_config.hpp"

namespace auv::baremetal {

Status replay_app_config(AppConfig* out) {
  AppConfig a;
  const Status s = paper_controller_config(0, &a.controller);
  if (s != Status::kOk) return s;
  // Scheme (a) with the firmware's weights for it, as the paper scenario runs it (docs/solver.md,
  // "Weights": Table 2's R1, R2, Q2 do not converge with vehicle set A).
  a.controller.scheme = Scheme::kHierarchicalDlmpc;
  a.controller.weights = hierarchical_dlmpc_weights();
  // The SIL's supervision timeouts (sim_host/can_sil app_config): 5 periods each.
  a.frame_mode = can::FrameMode::kFd;
  a.nav_timeout = 5 * a.controller.nav_period;
  a.neighbour_timeout = 5 * a.controller.control_period;
  a.recovery_hold = 5 * a.controller.control_period;
  a.autostart = true;
  *out = a;
  return Status::kOk;
}

}  // namespace auv::baremetal
