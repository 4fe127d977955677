#include "firmware/control/controller_config.hpp"

#include <cmath>

namespace auv {
namespace {

bool positive(const Vec5& v) {
  for (int k = 0; k < 5; ++k) {
    if (!std::isfinite(v[k]) || v[k] <= R(0)) return false;
  }
  return true;
}

}  // namespace

MpcWeights hierarchical_dlmpc_weights() {
  MpcWeights w;
  w.q1 << R(1e3), R(1e3), R(1e3), R(3e4), R(3e4);
  w.qij << R(1e3), R(1e3), R(1e3), R(10), R(10);
  w.q2 = Vec5::Constant(R(1e2));
  w.r1 << R(40), R(40), R(40), R(100), R(100);
  w.r2 = Vec5::Constant(R(2e-5));
  return w;
}

Vec5 force_limited_velocity(const VehicleParams& p, const Limits& l, real_t force_share,
                            real_t munk_share) {
  Vec5 cap = l.nu_max;
  if (force_share > R(0)) {
    for (int k = 0; k < 3; ++k) {
      // d_l v + d_q v^2 = share tau_max, the positive root (the stable form for small d_q).
      const real_t f = force_share * l.tau_max[k];
      const real_t dl = p.linear_damping[k], dq = p.quadratic_damping[k];
      real_t v = cap[k];
      if (dq > R(0)) {
        v = R(2) * f / (dl + std::sqrt(dl * dl + R(4) * dq * f));
      } else if (dl > R(0)) {
        v = f / dl;
      }
      if (v < cap[k]) cap[k] = v;
    }
  }
  if (munk_share > R(0)) {
    // Yaw: |m22 - m11| u v, pitch: |m11 - m33| u w; the secondary axis (v, w) gives way.
    const real_t dy = std::fabs(p.mass[1] - p.mass[0]);
    const real_t dp = std::fabs(p.mass[0] - p.mass[2]);
    const real_t ny = munk_share * l.tau_max[4], np = munk_share * l.tau_max[3];
    if (dy * cap[0] * cap[1] > ny) cap[1] = ny / (dy * cap[0]);
    if (dp * cap[0] * cap[2] > np) cap[2] = np / (dp * cap[0]);
  }
  return cap;
}

ObserverSettings observer_settings(const ControllerConfig& c) {
  ObserverSettings o;
  // Scheme (b) runs with its own observer (the linear ESO of [30]); every other scheme with
  // the configured one (the FFTESO by default).
  o.kind = c.scheme == Scheme::kConventionalDlmpc ? c.conventional.observer_kind : c.observer_kind;
  o.alpha1 = c.observer.alpha1;
  o.beta1 = c.observer.beta1;
  o.beta2 = c.observer.beta2;
  o.beta3 = c.observer.beta3;
  o.leso_bandwidth = c.leso_bandwidth;
  o.nav_period = seconds(c.nav_period);
  return o;
}

PathLimits path_limits(const Limits& l) {
  PathLimits p;
  p.speed_max = kPathBoxShare * l.nu_max[kU];
  p.yaw_rate_max = kPathBoxShare * l.nu_max[kR];
  p.pitch_rate_max = kPathBoxShare * l.nu_max[kQ];
  p.pitch_max = kPathBoxShare * l.theta_max;
  p.accel_max = kPathAccelMax;
  p.z_min = l.z_min;
  p.z_max = l.z_max;
  return p;
}

OffsetBounds offset_bounds(const Limits& l) {
  return OffsetBounds{(R(1) - kPathBoxShare) * l.nu_max[kU], kPathAccelMax};
}

Status validate(const ControllerConfig& c) {
  if (validate(c.nominal) != Status::kOk) return Status::kInvalidArgument;
  if (!positive(c.gains.kp) || !positive(c.gains.kv) || !positive(c.gains.lambda1) ||
      !positive(c.gains.lambda2)) {
    return Status::kInvalidArgument;
  }
  if (!positive(c.limits.nu_max) || !positive(c.limits.tau_max)) return Status::kInvalidArgument;
  if (!(c.limits.theta_max > R(0) && c.limits.theta_max < R(1.5))) {
    return Status::kInvalidArgument;
  }
  if (!(c.limits.z_min < c.limits.z_max)) return Status::kInvalidArgument;
  if (c.horizon < 1 || c.horizon > kMaxHorizon) return Status::kCapacity;
  if (c.control_period == 0 || c.nav_period == 0) return Status::kInvalidArgument;
  if (c.neighbours.count > kMaxNeighbours) return Status::kCapacity;
  if (check(observer_settings(c)) != ObserverCheck::kOk) return Status::kInvalidArgument;
  if (!(c.mpc.model_uncertainty >= R(0) && c.mpc.model_uncertainty <= R(10)) ||
      !(c.mpc.velocity_margin >= R(0) && c.mpc.velocity_margin <= R(0.5)) ||
      !(c.mpc.lyapunov_share > R(0) && c.mpc.lyapunov_share <= R(1)) ||
      !(c.mpc.force_share >= R(0) && c.mpc.force_share <= R(1)) ||
      !(c.mpc.munk_share >= R(0) && c.mpc.munk_share <= R(1)) ||
      !(c.mpc.coupling_radius >= R(0) && std::isfinite(c.mpc.coupling_radius)) ||
      !(c.mpc.pitch_budget_share >= R(0) && c.mpc.pitch_budget_share <= R(1)) ||
      !(c.mpc.yaw_budget_share >= R(0) && c.mpc.yaw_budget_share <= R(1)) ||
      !(c.mpc.attitude_floor > R(0) && c.mpc.attitude_floor <= R(1.5))) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

}  // namespace auv
