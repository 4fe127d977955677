#include "firmware/control/astasmc.hpp"

#include <cmath>

#include "firmware/core/math.hpp"

namespace auv {
namespace {

real_t sign(real_t x) {
  return x > R(0) ? R(1) : (x < R(0) ? R(-1) : R(0));
}

bool positive(const Vec5& v) {
  for (int k = 0; k < 5; ++k) {
    if (!std::isfinite(v[k]) || v[k] <= R(0)) return false;
  }
  return true;
}

bool positive(real_t x) {
  return std::isfinite(x) && x > R(0);
}

}  // namespace

AstasmcGains astasmc_gains_default() {
  AstasmcGains g;
  // Why each value: docs/baselines.md (sweep over lambda and the adaptation rate).
  g.lambda << R(0.5), R(0.5), R(0.5), R(1), R(1);
  g.mu << R(0.05), R(0.05), R(0.05), R(0.02), R(0.02);
  g.alpha_init << R(0.5), R(0.5), R(0.5), R(0.2), R(0.2);
  g.alpha_min << R(0.05), R(0.05), R(0.05), R(0.02), R(0.02);
  g.alpha_max << R(2), R(2), R(2), R(1), R(1);
  g.v_max << R(0.5), R(0.5), R(0.5), R(0.2), R(0.2);
  g.omega1 = R(1);
  g.gamma1 = R(2);
  g.epsilon = R(1);
  g.leader_gain = R(1);
  return g;
}

Status validate(const AstasmcGains& g) {
  if (!positive(g.lambda) || !positive(g.mu) || !positive(g.alpha_init) || !positive(g.alpha_min) ||
      !positive(g.alpha_max) || !positive(g.v_max)) {
    return Status::kInvalidArgument;
  }
  if (!positive(g.omega1) || !positive(g.gamma1) || !positive(g.epsilon) ||
      !positive(g.leader_gain)) {
    return Status::kInvalidArgument;
  }
  for (int k = 0; k < 5; ++k) {
    if (g.alpha_min[k] > g.alpha_init[k] || g.alpha_init[k] > g.alpha_max[k]) {
      return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

Vec5 super_twisting_step(const AstasmcGains& g, real_t h, const Vec5& sigma,
                         SuperTwistingState* s) {
  const real_t rate = g.omega1 * std::sqrt(g.gamma1 / R(2));
  Vec5 u;
  for (int k = 0; k < 5; ++k) {
    const real_t a = s->alpha[k];
    const real_t sg = sign(sigma[k]);
    u[k] = -a * std::sqrt(std::fabs(sigma[k])) * sg + s->v[k];
    const real_t beta = R(2) * g.epsilon * a;
    s->v[k] = clamp(s->v[k] - h * (beta / R(2)) * sg, -g.v_max[k], g.v_max[k]);
    s->alpha[k] =
        clamp(a + h * rate * sign(std::fabs(sigma[k]) - g.mu[k]), g.alpha_min[k], g.alpha_max[k]);
  }
  return u;
}

NeighbourState neighbour_state(const TrajectoryBroadcast& b, time_us t) {
  NeighbourState out;
  if (b.length == 0) return out;
  const std::uint8_t last = static_cast<std::uint8_t>(b.length - 1);
  std::uint8_t n = 0;
  if (t > b.stamp && b.period > 0) {
    const time_us k = (t - b.stamp + b.period / 2) / b.period;
    n = k > last ? last : static_cast<std::uint8_t>(k);
  }
  out.eta = b.eta[n];
  if (last == 0 || b.period == 0) return out;
  const real_t h = seconds(b.period);
  const std::uint8_t a = n < last ? n : static_cast<std::uint8_t>(last - 1);
  out.eta_dot = pose_error(b.eta[a + 1], b.eta[a]) / h;
  return out;
}

Status AstasmcLaw::configure(const AstasmcGains& gains, const Model& nominal, const Vec5& tau_max,
                             real_t period) {
  if (validate(gains) != Status::kOk || !positive(tau_max) || !positive(period)) {
    return Status::kInvalidArgument;
  }
  g_ = gains;
  model_ = nominal;
  tau_max_ = tau_max;
  h_ = period;
  reset();
  return Status::kOk;
}

void AstasmcLaw::reset() {
  st_.v = Vec5::Zero();
  st_.alpha = g_.alpha_init;
}

Status AstasmcLaw::step(const AstasmcInput& in, AstasmcOutput* out) {
  if (out == nullptr || in.neighbours == nullptr) return Status::kInvalidArgument;
  if (!all_finite(in.eta) || !all_finite(in.nu)) return Status::kNonFinite;
  const Mat5 j = kinematics_J(in.eta);
  const Vec5 eta_dot = j * in.nu;

  // Consensus error and its rate; deg = b_i + sum of the neighbours actually heard.
  const real_t b = g_.leader_gain;
  Vec5 e = b * pose_error(in.eta, in.eta_ir);
  Vec5 e_dot = b * (eta_dot - in.eta_r_dot);
  real_t deg = b;
  const NeighbourSet& ns = *in.neighbours;
  for (std::uint8_t k = 0; k < ns.count && k < kMaxNeighbours; ++k) {
    if (in.neighbour_valid == nullptr || in.neighbour == nullptr || !in.neighbour_valid[k]) {
      continue;
    }
    const real_t a = ns.weight[k];
    // (eta_i - d_ir) - (eta_j - d_jr) = eta_i - (eta_j + d_ij), angles wrapped.
    e += a * pose_error(in.eta, in.neighbour[k].eta + ns.relative[k]);
    e_dot += a * (eta_dot - in.neighbour[k].eta_dot);
    deg += a;
  }
  const Vec5 sigma = e_dot + g_.lambda.cwiseProduct(e);

  AstasmcOutput& o = *out;
  o.alpha = st_.alpha;
  const Vec5 u = super_twisting_step(g_, h_, sigma, &st_);

  // Earth-frame acceleration that makes sigma' = u (neighbours' accelerations taken as 0).
  const Vec5 eta_ddot_cmd = (b * in.eta_r_ddot - g_.lambda.cwiseProduct(e_dot) + u) / deg;
  const Mat5 j_dot = kinematics_J_dot(in.eta, eta_dot);
  const Vec5 nu_dot_cmd = kinematics_J_inv(in.eta) * (eta_ddot_cmd - j_dot * in.nu);
  const Vec5 tau_raw =
      model_.mass.cwiseProduct(nu_dot_cmd) + model_.coriolis(in.nu) + model_.damping(in.nu);

  o.e = e;
  o.e_dot = e_dot;
  o.sigma = sigma;
  o.nu_dot_cmd = nu_dot_cmd;
  o.tau_raw = tau_raw;
  o.tau = clip(tau_raw, tau_max_);
  o.saturated = (o.tau - tau_raw).cwiseAbs().maxCoeff() > R(0);
  if (!all_finite(o.tau)) return Status::kNonFinite;
  return Status::kOk;
}

}  // namespace auv
