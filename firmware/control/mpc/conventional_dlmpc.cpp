#include "firmware/control/mpc/conventional_dlmpc.hpp"

#include <cmath>
#include <limits>

#include "firmware/control/mpc/neighbour_targets.hpp"
#include "firmware/control/slot_reference.hpp"
#include "firmware/core/math.hpp"

namespace auv {

template <int N>
Status ConventionalDlmpc<N>::step(const ControllerConfig& c, const Model& model, const Input& in,
                                  Output* out) {
  const real_t h = seconds(c.control_period);
  const real_t t = seconds(in.t);
  const real_t inf = std::numeric_limits<real_t>::infinity();
  const ConventionalDlmpcSettings& g = c.conventional;
  const bool literal = c.mpc.literal_input_cost;

  Problem& p = problem_;
  OcpData<Dims>& d = data_;
  p.h = h;
  p.model = model;
  p.tau_d = in.tau_d_hat;
  p.q1 = c.weights.q1;
  p.qij = c.weights.qij;
  p.q2 = c.weights.q2;
  ReferenceSample r0{};
  for (int k = 0; k <= N; ++k) {
    const ReferenceSample r = slot_reference(c, t + static_cast<real_t>(k) * h);
    if (k == 0) r0 = r;
    const std::size_t i = static_cast<std::size_t>(k);
    p.eta_ref[i] = r.eta + c.offset;
    p.nu_ref[i] = kinematics_J_inv(p.eta_ref[i]) * r.eta_dot;
  }
  for (int k = 0; k < N; ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    const Vec5& v0 = p.nu_ref[i];
    const Vec5& v1 = p.nu_ref[i + 1];
    // Feed-forward: the force that holds the reference's body velocity.
    d.u_ref[i] = literal ? Vec5(Vec5::Zero())
                         : Vec5(model.coriolis(v0) + model.damping(v0) +
                                model.mass.cwiseProduct(v1 - v0) / h - in.tau_d_hat);
  }
  p.neighbour_count = neighbour_targets<N>(c.neighbours, in.t, in.neighbour_plan,
                                           in.have_neighbour_plan, &p.weight, &p.neighbour_target);

  d.x0.template head<5>() = in.eta;
  d.x0.template tail<5>() = in.nu;
  d.r = c.weights.r2;
  d.u_lo = -c.limits.tau_max;
  d.u_hi = c.limits.tau_max;
  d.u0_lo = d.u_lo;
  d.u0_hi = d.u_hi;
  d.x_lo = Vec10::Constant(-inf);
  d.x_hi = Vec10::Constant(inf);
  d.x_lo[kZ] = c.limits.z_min;
  d.x_hi[kZ] = c.limits.z_max;
  d.x_lo[kTheta] = -c.limits.theta_max;
  d.x_hi[kTheta] = c.limits.theta_max;
  d.x_lo.template tail<5>() = -c.limits.nu_max;
  d.x_hi.template tail<5>() = c.limits.nu_max;
  d.x1_lo = d.x_lo;
  d.x1_hi = d.x_hi;

  // Contraction constraint of [30] (see the header).
  const Mat5 j = kinematics_J(in.eta);
  const Mat5 j_inv = kinematics_J_inv(in.eta);
  const Vec5 e = pose_error(in.eta, p.eta_ref[0]);
  const Vec5 eta_dot = j * in.nu;
  const Vec5 eta_rr_dot = r0.eta_dot - g.lambda.cwiseProduct(e);
  const Vec5 s = eta_dot - eta_rr_dot;
  const Vec5 nu_r = j_inv * eta_rr_dot;
  const Vec5 eta_rr_ddot = r0.eta_ddot - g.lambda.cwiseProduct(eta_dot - r0.eta_dot);
  const Vec5 nu_r_dot = j_inv * (eta_rr_ddot - kinematics_J_dot(in.eta, eta_dot) * nu_r);
  const Mat5 c_nu = model.C(in.nu);
  const Vec5 tau_bs_raw = model.mass.cwiseProduct(nu_r_dot) + c_nu * nu_r + model.D(in.nu) * nu_r -
                          j.transpose() * (g.kp.cwiseProduct(e) + g.kd.cwiseProduct(s)) -
                          in.tau_d_hat;
  const Vec5 tau_bs = clip(tau_bs_raw, c.limits.tau_max);
  d.a = j_inv * s;
  d.b = d.a.dot(tau_bs);

  if (sol_.valid) Solver::shift(&sol_);
  out->stats = Solver::solve(p, d, c.mpc.velocity, &ws_, &sol_);
  if (out->stats.status == SolverStatus::kNumericalFailure) {
    sol_.valid = false;
    return Status::kNonFinite;
  }
  out->tau = sol_.u[0];
  for (int k = 0; k <= N; ++k) {
    out->eta_plan[static_cast<std::size_t>(k)] =
        sol_.x[static_cast<std::size_t>(k)].template head<5>();
  }
  out->eta_error = e;
  const Mat5 m_eta = j_inv.transpose() * model.M() * j_inv;
  out->v_b = R(0.5) * e.dot(g.kp.cwiseProduct(e)) + R(0.5) * s.dot(m_eta * s);
  out->rate_cmd = d.a.dot(out->tau);
  out->rate_bound = d.b;
  out->comparison_clipped = (tau_bs - tau_bs_raw).cwiseAbs().maxCoeff() > R(0);
  return Status::kOk;
}

template class ConventionalDlmpc<static_cast<int>(kDefaultHorizon)>;

}  // namespace auv
