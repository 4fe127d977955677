#include "firmware/baremetal/replay_config.hpp"

#include "firmware/control/paper_config.hpp"

namespace auv::baremetal {

Status replay_app_config(AppConfig* out) {
  // Built in *out itself (the caller's default AppConfig): a local or temporary AppConfig
  // would be one more ControllerConfig on the stack.
  AppConfig& a = *out;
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
  return Status::kOk;
}

}  // namespace auv::baremetal
