#include "firmware/control/paper_config.hpp"

namespace auv {
namespace {

Vec5 v5(real_t a, real_t b, real_t c, real_t d, real_t e) {
  Vec5 v;
  v << a, b, c, d, e;
  return v;
}

Vec5 offset(std::uint8_t i) {
  switch (i) {
    case 0:
      return v5(R(0), R(0), R(8), R(0), R(0));
    case 1:
      return v5(R(0), R(-6), R(0), R(0), R(0));
    case 2:
      return v5(R(0), R(0), R(-8), R(0), R(0));
    default:
      return v5(R(0), R(6), R(0), R(0), R(0));
  }
}

}  // namespace

Vec5 paper_initial_pose(std::uint8_t index) {
  switch (index) {
    case 0:
      return v5(R(17), R(28), R(-2), R(0.08), R(2));
    case 1:
      return v5(R(21), R(23), R(-8), R(0.06), R(2));
    case 2:
      return v5(R(20), R(8), R(-6), R(-0.05), R(2.3));
    default:
      return v5(R(30), R(17), R(-3), R(-0.06), R(2.6));
  }
}

Status paper_controller_config(std::uint8_t index, ControllerConfig* out) {
  if (out == nullptr || index >= kPaperVehicleCount) return Status::kInvalidArgument;
  ControllerConfig c;
  c.vehicle_index = index;
  c.scheme = Scheme::kBackstepping;
  c.nominal = vehicle_params_set_a();
  c.reference = helix_path(helix_params_paper());
  c.offset = offset(index);

  FormationGraph g;
  g.vehicle_count = kPaperVehicleCount;
  for (std::uint8_t i = 0; i < kPaperVehicleCount; ++i) {
    g.offset[i] = offset(i);
    // Directed ring: AUV i receives from AUV i-1 (a21 = a32 = a43 = a14 = 1).
    g.adjacency[i][(i + kPaperVehicleCount - 1) % kPaperVehicleCount] = R(1);
  }
  const Status s = neighbours_of(g, index, &c.neighbours);
  if (s != Status::kOk) return s;

  c.gains.kp = v5(R(5), R(5), R(5), R(1), R(1));
  c.gains.kv = v5(R(3), R(3), R(3), R(1), R(1));
  c.gains.lambda1 = Vec5::Ones();
  c.gains.lambda2 = Vec5::Ones();
  c.weights.q1 = v5(R(1e3), R(1e3), R(1e3), R(1e2), R(1e2));
  c.weights.qij = v5(R(1e3), R(1e3), R(1e3), R(10), R(10));
  c.weights.q2 = v5(R(1e2), R(1e2), R(1e2), R(10), R(10));
  c.weights.r1 = Vec5::Constant(R(1e-2));
  c.weights.r2 = Vec5::Constant(R(1e-1));
  c.observer.alpha1 = R(0.75);
  c.observer.beta1 = R(0.8);
  c.observer.beta2 = R(0.7);
  c.observer.beta3 = R(0.2);
  c.limits.nu_max = v5(R(2), R(1.2), R(0.7), R(0.1), R(0.3));
  c.limits.tau_max = Vec5::Constant(R(500));
  c.limits.z_min = R(-100);
  c.limits.z_max = R(20);
  c.limits.theta_max = R(0.5);
  c.control_period = 100000;
  c.nav_period = 20000;
  c.horizon = static_cast<std::uint8_t>(kDefaultHorizon);
  *out = c;
  return Status::kOk;
}

}  // namespace auv
