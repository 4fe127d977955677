#include "firmware/control/mpc/hierarchical_dlmpc.hpp"

#include <cmath>
#include <limits>

#include "firmware/control/backstepping.hpp"
#include "firmware/control/mpc/neighbour_targets.hpp"
#include "firmware/control/slot_reference.hpp"
#include "firmware/core/math.hpp"

namespace auv {

namespace {

// What the position layer's Lyapunov constraint (16') is built from (also diagnostics).
struct PositionTerms {
  ReferenceSample r0{};   // reference at t
  Vec5 e = Vec5::Zero();  // pose error
  VirtualVelocity vv{};   // bounded virtual law (14)
  real_t bound = 0;       // -s_p e^T L1 Kp e
};

// What the velocity layer's Lyapunov constraint (23') is built from (also diagnostics).
struct VelocityTerms {
  Vec5 nu_d = Vec5::Zero();      // first velocity of the position plan
  Vec5 nu_d_dot = Vec5::Zero();  // its rate, limited to what the admissible box realises
  Vec5 ve = Vec5::Zero();        // velocity error
  VirtualForce vf{};             // bounded virtual law (21)
  real_t bound = 0;              // -s_v ve^T L2 Kv ve
};

// Braking box: per body axis, the command toward the slot is held to the speed (relative to
// the feed-forward ff) from which share * tau_max / m stops the vehicle within the remaining
// body-frame error eb, ff + sqrt(2 a |eb|): the switching curve of a time-optimal stop, which
// the kinematic plan cannot see within its horizon. ff stays inside.
inline void braking_box(const Model& model, const Limits& l, real_t share, const Vec5& eb,
                        const Vec5& ff, Vec5* lo, Vec5* hi) {
  // Near the slot the curve would pin the commands to ff (sqrt(2 a |eb|) -> 0) and take the
  // room the plan needs to reject disturbances: a floor of this share of the velocity box.
  constexpr real_t kBrakeFloor = R(0.05);
  for (int i = 0; i < 5; ++i) {
    const real_t a = share * l.tau_max[i] / model.mass[i];
    const real_t v = std::sqrt(R(2) * a * std::fabs(eb[i])) + kBrakeFloor * l.nu_max[i];
    if (eb[i] > R(0)) {
      const real_t b = clamp(ff[i] - v, (*lo)[i], (*hi)[i]);
      if (b > (*lo)[i]) (*lo)[i] = b;
    } else {
      const real_t b = clamp(ff[i] + v, (*lo)[i], (*hi)[i]);
      if (b < (*hi)[i]) (*hi)[i] = b;
    }
  }
}

// Munk box: the yaw and pitch moments of diagonal motion, (m22 - m11) u v and (m11 - m33) u w,
// held to share of the yaw and pitch moment limits by capping v and w at the surge the vehicle
// has (measured) or is asked to hold (ff), whichever is larger. ff stays inside.
inline void munk_box(const Model& model, const Limits& l, real_t yaw_share, real_t pitch_share,
                     const Vec5& nu, const Vec5& ff, Vec5* lo, Vec5* hi) {
  const real_t u = std::fmax(std::fabs(nu[0]), std::fabs(ff[0]));
  if (!(u > R(1e-3))) return;
  const real_t dm[2] = {std::fabs(model.mass[1] - model.mass[0]),
                        std::fabs(model.mass[0] - model.mass[2])};
  const real_t moment[2] = {yaw_share * l.tau_max[4], pitch_share * l.tau_max[3]};
  for (int j = 0; j < 2; ++j) {
    if (!(dm[j] > R(0)) || !(moment[j] > R(0))) continue;
    const int i = 1 + j;  // v (yaw), w (pitch)
    const real_t cap = std::fmax(moment[j] / (dm[j] * u), std::fabs(ff[i]));
    if ((*hi)[i] > cap) (*hi)[i] = cap > (*lo)[i] ? cap : (*lo)[i];
    if ((*lo)[i] < -cap) (*lo)[i] = -cap < (*hi)[i] ? -cap : (*hi)[i];
  }
}

// Attitude rate budget: pitch and yaw may leave their reference by at most share * (rate
// limit) * (time left), the time left being the largest body-axis error over the plan's speed
// on that axis (the time the position still needs at full plan speed), never less than the
// floor. Far from the slot the vehicle may pitch (yaw) to use the velocity box's diagonals; the
// budget shrinks with the error, so turning back at share of the rate limit ends when the
// position arrives, which the 1 s horizon cannot see. The budget is held through the plan's
// rate box (exact in the QP, unlike a state box under the augmented Lagrangian): away from the
// reference the rate is at most the room left spread over the horizon; beyond the budget it
// must come back at least at the rate the budget shrinks, share * rate limit (rates relative to
// the reference's own, the feed-forward: a yaw over its budget is sent back even while the
// reference turns). The attitude weight of Q1 is divided by
// (budget / floor)^2, so inside the budget the error is weighed against it and near the slot the
// full weight holds.
template <int N, class Problem, class Data>
void attitude_budget(const ControllerConfig& c, const MpcInput& in, real_t h, const Vec5& ff,
                     Problem* pp, Data* pd) {
  const Vec5 eb = kinematics_J_inv(in.eta) * pose_error(in.eta, pp->eta_ref[0]);
  const Vec5 plan_max = (R(1) - c.mpc.velocity_margin) * c.limits.nu_max;
  real_t t_left = 0;
  for (int i = 0; i < 3; ++i) t_left = std::fmax(t_left, std::fabs(eb[i]) / plan_max[i]);
  const real_t share[2] = {c.mpc.pitch_budget_share, c.mpc.yaw_budget_share};
  const std::size_t angle[2] = {kTheta, kPsi};
  const std::size_t rate[2] = {kQ, kR};
  const real_t floor = c.mpc.attitude_floor;
  const real_t span = static_cast<real_t>(N) * h;
  for (int j = 0; j < 2; ++j) {
    if (!(share[j] > R(0))) continue;
    const std::size_t a = angle[j];
    const std::size_t q = rate[j];
    const real_t shrink = share[j] * c.limits.nu_max[q];
    const real_t budget = std::fmax(floor, shrink * t_left);
    const real_t dev = -wrap_angle(pp->eta_ref[0][a] - in.eta[a]);  // angle - reference
    const real_t room = budget - std::fabs(dev);
    // Largest rate away from the reference (negative: the least rate back toward it).
    const real_t away = room >= R(0) ? room / span : -std::fmin(plan_max[q], shrink);
    // The rate relative to the reference's own (the feed-forward), clipped into the plan box.
    if (dev > R(0)) {
      const real_t hi = clamp(ff[q] + away, pd->u_lo[q], pd->u_hi[q]);
      if (hi < pd->u_hi[q]) pd->u_hi[q] = hi;
    } else {
      const real_t lo = clamp(ff[q] - away, pd->u_lo[q], pd->u_hi[q]);
      if (lo > pd->u_lo[q]) pd->u_lo[q] = lo;
    }
    const real_t ratio = floor / budget;
    pp->q1[a] *= ratio * ratio;
  }
}

// Position layer (10)-(11): reference and feed-forward along the horizon, neighbour targets,
// velocity box (narrowed by the Munk and braking boxes), depth and pitch box; returns the
// reference at t.
template <int N, class Problem, class Data>
ReferenceSample position_reference_and_boxes(const ControllerConfig& c, const Model& model,
                                             const MpcInput& in, real_t h, Problem* pp, Data* pd) {
  const real_t t = seconds(in.t);
  const real_t inf = std::numeric_limits<real_t>::infinity();
  pp->h = h;
  pp->q1 = c.weights.q1;
  pp->qij = c.weights.qij;
  ReferenceSample r0{};
  for (int k = 0; k <= N; ++k) {
    const ReferenceSample r = slot_reference(c, t + static_cast<real_t>(k) * h);
    if (k == 0) r0 = r;
    const Vec5 eta_ir = r.eta + c.offset;
    pp->eta_ref[static_cast<std::size_t>(k)] = eta_ir;
    if (k < N) {
      // Feed-forward: the body velocity that moves along the reference, J^-1(eta_ir) eta_r'.
      pd->u_ref[static_cast<std::size_t>(k)] = c.mpc.literal_input_cost
                                                   ? Vec5(Vec5::Zero())
                                                   : Vec5(kinematics_J_inv(eta_ir) * r.eta_dot);
    }
  }
  pp->neighbour_count =
      neighbour_targets<N>(c.neighbours, in.t, in.neighbour_plan, in.have_neighbour_plan,
                           &pp->weight, &pp->neighbour_target);
  if (c.mpc.coupling_radius > R(0)) {
    // Gated coupling (docs/solver.md): a neighbour whose slot error e_j is large against our
    // own e_i (plus the radius) hardly pulls, so a vehicle near its slot does not wait for a
    // far one, while a far vehicle and every vehicle near the slots keep the full Qij.
    const Vec5 ei = pose_error(in.eta, pp->eta_ref[0]);
    const real_t r2 = c.mpc.coupling_radius * c.mpc.coupling_radius;
    const real_t own = r2 + ei.head<3>().squaredNorm();
    for (std::uint8_t j = 0; j < pp->neighbour_count; ++j) {
      // The neighbour's slot error, target_j,0 - eta_ir,0 = eta_j - eta_jr (position part).
      const Vec5 ej = pose_error(pp->neighbour_target[j][0], pp->eta_ref[0]);
      pp->weight[j] /= R(1) + ej.head<3>().squaredNorm() / own;
    }
  }
  pd->x0 = in.eta;
  pd->r = c.weights.r1;
  // The velocity commands keep the velocity layer's margin inside the box (docs/solver.md,
  // "Velocity box"): a plan on nu_max itself would ask the velocity layer to sit on a bound its
  // first-input box keeps it off, and (23') could then not be met.
  const Vec5 nu_plan_max =
      force_limited_velocity(c.nominal, c.limits, c.mpc.force_share, c.mpc.munk_share);
  pd->u_lo = -(R(1) - c.mpc.velocity_margin) * nu_plan_max;
  pd->u_hi = (R(1) - c.mpc.velocity_margin) * nu_plan_max;
  if (c.mpc.brake_share > R(0) || c.mpc.munk_yaw_share > R(0) || c.mpc.munk_pitch_share > R(0)) {
    const Mat5 j_inv = kinematics_J_inv(in.eta);
    const Vec5 ff = j_inv * r0.eta_dot;
    munk_box(model, c.limits, c.mpc.munk_yaw_share, c.mpc.munk_pitch_share, in.nu, ff, &pd->u_lo,
             &pd->u_hi);
    if (c.mpc.brake_share > R(0)) {
      const Vec5 eb = j_inv * pose_error(in.eta, pp->eta_ref[0]);
      braking_box(model, c.limits, c.mpc.brake_share, eb, ff, &pd->u_lo, &pd->u_hi);
    }
  }
  if (c.mpc.pitch_budget_share > R(0) || c.mpc.yaw_budget_share > R(0)) {
    attitude_budget<N>(c, in, h, Vec5(kinematics_J_inv(in.eta) * r0.eta_dot), pp, pd);
  }
  pd->u0_lo = pd->u_lo;
  pd->u0_hi = pd->u_hi;
  pd->x_lo = Vec5::Constant(-inf);
  pd->x_hi = Vec5::Constant(inf);
  pd->x_lo[kZ] = c.limits.z_min;
  pd->x_hi[kZ] = c.limits.z_max;
  pd->x_lo[kTheta] = -c.limits.theta_max;
  pd->x_hi[kTheta] = c.limits.theta_max;
  pd->x1_lo = pd->x_lo;
  pd->x1_hi = pd->x_hi;
  return r0;
}

// (16'): e^T L1 (J nu0 - eta_r') <= -s_p e^T L1 Kp e, linear in nu0.
template <class Data>
PositionTerms position_lyapunov(const ControllerConfig& c, const MpcInput& in,
                                const ReferenceSample& r0, const Vec5& eta_ref0, Data* pd) {
  const BacksteppingGains& g = c.gains;
  PositionTerms pt;
  pt.r0 = r0;
  pt.e = pose_error(in.eta, eta_ref0);
  const Vec5 eta_dot = kinematics_J(in.eta) * in.nu;
  pt.vv = position_virtual_law(in.eta, eta_dot, pt.e, r0.eta_dot, r0.eta_ddot, g.kp, pd->u_hi);
  if (c.mpc.brake_share > R(0) || c.mpc.munk_yaw_share > R(0) || c.mpc.munk_pitch_share > R(0)) {
    // The comparison law in the plan's own box (the braking box need not be symmetric).
    const Mat5 j_inv = kinematics_J_inv(in.eta);
    const BoxScale bs = box_scale(Vec5(j_inv * r0.eta_dot),
                                  Vec5(-(j_inv * g.kp.cwiseProduct(pt.e))), pd->u0_lo, pd->u0_hi);
    pt.vv.scale = bs.s;
    pt.vv.ff_fits = bs.ff_fits;
  }
  const Vec5 l1e = g.lambda1.cwiseProduct(pt.e);
  pt.bound = -c.mpc.lyapunov_share * pt.vv.scale * l1e.dot(g.kp.cwiseProduct(pt.e));
  pd->a = kinematics_J(in.eta).transpose() * l1e;
  pd->b = pt.bound + l1e.dot(r0.eta_dot);
  return pt;
}

// Velocity layer (17)-(18), reference = the whole optimal velocity sequence, and its velocity
// box narrowed to the pitch rate that keeps theta inside its box.
template <int N, class Problem, class Data, class Plan>
void velocity_reference_and_box(const ControllerConfig& c, const Model& model, const MpcInput& in,
                                const Plan& plan, real_t h, Problem* vp, Data* vd) {
  vp->h = h;
  vp->model = model;
  vp->tau_d = in.tau_d_hat;
  vp->q2 = c.weights.q2;
  // nu_k (k = 1..N) tracks the velocity commanded over the interval before it, nu_d,k-1: the
  // position layer assumed nu = plan[k-1] on [(k-1)h, kh), so the velocity layer reaches the
  // first command after one sample rather than skipping it.
  vp->nu_ref[0] = plan[0];
  for (int k = 1; k <= N; ++k) {
    vp->nu_ref[static_cast<std::size_t>(k)] = plan[static_cast<std::size_t>(k - 1)];
  }
  for (int k = 0; k < N; ++k) {
    const Vec5& v0 = plan[static_cast<std::size_t>(k)];
    const Vec5& v1 = plan[static_cast<std::size_t>(k + 1 < N ? k + 1 : N - 1)];
    // Feed-forward: C nu_d + D nu_d + M nu_d' - tau_d_hat, the force that follows the plan.
    vd->u_ref[static_cast<std::size_t>(k)] =
        c.mpc.literal_input_cost ? Vec5(Vec5::Zero())
                                 : Vec5(model.coriolis(v0) + model.damping(v0) +
                                        model.mass.cwiseProduct(v1 - v0) / h - in.tau_d_hat);
  }
  vd->x0 = in.nu;
  vd->r = c.weights.r2;
  vd->u_lo = -c.limits.tau_max;
  vd->u_hi = c.limits.tau_max;
  vd->x_lo = -c.limits.nu_max;
  vd->x_hi = c.limits.nu_max;
  // The velocity layer's state is nu only: it cannot see the pitch box (11d) of the position
  // layer. Carry it down as a pitch-rate box: a q that keeps theta inside +-theta_max over the
  // horizon, theta + q N h in the box (theta' = q with phi = 0).
  const real_t span = static_cast<real_t>(N) * h;
  const real_t th = in.eta[kTheta];
  const real_t q_hi = (c.limits.theta_max - th) / span;
  const real_t q_lo = (-c.limits.theta_max - th) / span;
  if (q_hi < vd->x_hi[kQ]) vd->x_hi[kQ] = q_hi;
  if (q_lo > vd->x_lo[kQ]) vd->x_lo[kQ] = q_lo;
}

// The velocity one Euler step of h reaches when each axis is driven toward nu_target with the
// force that gets there in one step, clipped to +-tau_max.
inline Vec5 euler_step_toward(const Model& model, const Limits& l, const MpcInput& in,
                              const Vec5& nu_target, real_t h) {
  const Vec5 base = model.coriolis(in.nu) + model.damping(in.nu) - in.tau_d_hat;
  Vec5 nu1;
  for (int i = 0; i < 5; ++i) {
    const real_t tau =
        clamp(base[i] + model.mass[i] * (nu_target[i] - in.nu[i]) / h, -l.tau_max[i], l.tau_max[i]);
    nu1[i] = in.nu[i] + h * (tau - base[i]) / model.mass[i];
  }
  return nu1;
}

// Admissible first force (docs/solver.md, "Velocity box"): the plant applies tau_0 for h
// before the next solve can react, so the velocity it reaches must stay in the box even with
// model error. Per axis, the Euler step nu_1 = nu_0 + h (tau - base) / M + err with
// base = C nu + D nu - tau_d_hat and err the last measured one-step prediction error (the
// observer's estimate lags in the transient: a bias of a few 0.01 m/s per step) must land in
// (1 - margin) of the (pitch-narrowed) velocity box, with the room shrunk by
// 1 + model_uncertainty (a lighter vehicle goes further). Euler overestimates the step where
// damping grows along it. A velocity already outside the box gets the force that brings it
// back; the result is always inside the force box. base is evaluated at the step's midpoint
// nu_mid, estimated from the previous plan's prediction for t + h: in the transient the other
// axes' accelerations change the Coriolis coupling within the step by more than the box margin
// (q: ~0.01 rad/s when heave reverses at full force). When the new plan reverses an axis, that
// prediction is stale (it still follows the old plan), so a second midpoint comes from one
// Euler step toward the new plan's first velocity with the force clipped to its box; per axis
// the tighter room of the two is kept (at full-speed surge reversals the Munk moment of the old
// prediction took q and r up to 5 % past their box).
template <class Data>
void first_step_boxes(const ControllerConfig& c, const Model& model, const MpcInput& in,
                      const Vec5& nu_mid_previous, const Vec5& nu_mid_plan, const Vec5& err,
                      real_t h, Data* vd) {
  const Vec5 base_previous =
      model.coriolis(nu_mid_previous) + model.damping(nu_mid_previous) - in.tau_d_hat;
  const Vec5 base_plan = model.coriolis(nu_mid_plan) + model.damping(nu_mid_plan) - in.tau_d_hat;
  const real_t grow = R(1) + c.mpc.model_uncertainty;
  const real_t keep = R(1) - c.mpc.velocity_margin;
  for (int i = 0; i < 5; ++i) {
    const real_t room_hi = keep * vd->x_hi[i] - in.nu[i] - err[i];
    const real_t room_lo = keep * vd->x_lo[i] - in.nu[i] + err[i];
    const real_t m_h = model.mass[i] / h;
    const real_t base_hi = std::fmin(base_previous[i], base_plan[i]);
    const real_t base_lo = std::fmax(base_previous[i], base_plan[i]);
    real_t hi = base_hi + m_h * (room_hi >= R(0) ? room_hi / grow : room_hi * grow);
    real_t lo = base_lo + m_h * (room_lo <= R(0) ? room_lo / grow : room_lo * grow);
    hi = clamp(hi, vd->u_lo[i], vd->u_hi[i]);
    lo = clamp(lo, vd->u_lo[i], vd->u_hi[i]);
    if (lo > hi) lo = hi;
    vd->u0_lo[i] = lo;
    vd->u0_hi[i] = hi;
  }
  // The solver's own (RK4) prediction of nu_1 gets the same margin and error bound.
  for (int i = 0; i < 5; ++i) {
    real_t hi = keep * vd->x_hi[i] - err[i];
    real_t lo = keep * vd->x_lo[i] + err[i];
    if (lo > hi) lo = hi = R(0.5) * (vd->x_lo[i] + vd->x_hi[i]);
    vd->x1_lo[i] = lo;
    vd->x1_hi[i] = hi;
  }
}

// (23'): velocity part of (20) <= -s_v ve^T L2 Kv ve, linear in tau0.
template <int N, class Data, class Plan>
VelocityTerms velocity_lyapunov(const ControllerConfig& c, const Model& model, const MpcInput& in,
                                const Plan& plan, real_t h, Data* vd) {
  const BacksteppingGains& g = c.gains;
  VelocityTerms vt;
  vt.nu_d = plan[0];
  // The plan has no rate limit: (plan_1 - plan_0) / h can ask for accelerations no admissible
  // force produces (6 m/s^2 when the plan leaves its bound), and then (23') is feasible only at
  // a corner of the box (all axes saturated). Its reference acceleration is therefore limited,
  // per axis, to kReachableShare of what the admissible box leaves (the rest is for the
  // feedback term).
  vt.nu_d_dot = N > 1 ? Vec5((plan[1] - plan[0]) / h) : Vec5(Vec5::Zero());
  constexpr real_t kReachableShare = R(0.8);
  // Relative to the virtual law's own base (at nu_0), so that its feed-forward
  // base0 + M nu_d' lies in the admissible box whenever base0 does.
  const Vec5 base0 = model.coriolis(in.nu) + model.damping(in.nu) - in.tau_d_hat;
  for (int i = 0; i < 5; ++i) {
    // Accelerations the admissible box realises, shrunk about their middle (an interval
    // inside it even when holding the velocity, base0, is itself not admissible).
    const real_t a_hi = (vd->u0_hi[i] - base0[i]) / model.mass[i];
    const real_t a_lo = (vd->u0_lo[i] - base0[i]) / model.mass[i];
    const real_t mid = R(0.5) * (a_hi + a_lo);
    vt.nu_d_dot[i] = clamp(vt.nu_d_dot[i], mid + kReachableShare * (a_lo - mid),
                           mid + kReachableShare * (a_hi - mid));
  }
  vt.ve = in.nu - vt.nu_d;
  vt.vf = velocity_virtual_law(model, in.nu, vt.nu_d, vt.nu_d_dot, in.tau_d_hat, g.kv, vd->u0_lo,
                               vd->u0_hi);
  const Vec5 l2ve = g.lambda2.cwiseProduct(vt.ve);
  vt.bound = -c.mpc.lyapunov_share * vt.vf.scale * l2ve.dot(g.kv.cwiseProduct(vt.ve));
  const real_t vv_const = lyapunov_velocity_rate_part(model, in.nu, vt.ve, vt.nu_d_dot,
                                                      in.tau_d_hat, Vec5::Zero(), g.lambda2);
  vd->a = l2ve.cwiseQuotient(model.mass);
  vd->b = vt.bound - vv_const;
  return vt;
}

// The step's output: first force, plan and the Lyapunov diagnostics.
template <int N, class Output, class Solution>
void fill_output(const ControllerConfig& c, const Model& model, const MpcInput& in,
                 const PositionTerms& pt, const VelocityTerms& vt, const Solution& pos_sol,
                 const Solution& vel_sol, Output* out) {
  const BacksteppingGains& g = c.gains;
  out->tau = vel_sol.u[0];
  out->nu_d = vt.nu_d;
  for (int k = 0; k <= N; ++k) {
    out->eta_plan[static_cast<std::size_t>(k)] = pos_sol.x[static_cast<std::size_t>(k)];
  }
  out->eta_error = pt.e;
  out->v_p = lyapunov_position(pt.e, g.lambda1);
  out->v_v = lyapunov_velocity(vt.ve, g.lambda2, out->v_p);
  out->v_p_rate_cmd = lyapunov_position_rate(in.eta, pt.e, vt.nu_d, pt.r0.eta_dot, g.lambda1);
  out->v_p_rate_bound = pt.bound;
  out->v_v_rate_cmd = lyapunov_velocity_rate_part(model, in.nu, vt.ve, vt.nu_d_dot, in.tau_d_hat,
                                                  out->tau, g.lambda2);
  out->v_v_rate_bound = vt.bound;
  out->nu_scale = pt.vv.scale;
  out->tau_scale = vt.vf.scale;
}

// The position layer's settings with the step's joint factorisation budget applied: the
// budget less the velocity layer's reserve, within [1, the layer's own cap].
inline SolverSettings position_settings(const MpcSettings& m) {
  SolverSettings s = m.position;
  if (m.step_qp_iterations == 0) return s;
  const int left = static_cast<int>(m.step_qp_iterations) - static_cast<int>(m.velocity_qp_reserve);
  const int cap = left < 1 ? 1 : left;
  if (cap < static_cast<int>(s.max_qp_iterations)) {
    s.max_qp_iterations = static_cast<std::uint16_t>(cap);
  }
  return s;
}

// The velocity layer's settings with the step's joint factorisation budget applied: what the
// position layer left of it, within [1, the layer's own cap].
inline SolverSettings velocity_settings(const MpcSettings& m, std::uint16_t position_used) {
  SolverSettings s = m.velocity;
  if (m.step_qp_iterations == 0) return s;
  const int left = static_cast<int>(m.step_qp_iterations) - static_cast<int>(position_used);
  const int cap = left < 1 ? 1 : left;
  if (cap < static_cast<int>(s.max_qp_iterations)) {
    s.max_qp_iterations = static_cast<std::uint16_t>(cap);
  }
  return s;
}

}  // namespace

template <int N>
Status HierarchicalDlmpc<N>::step(const ControllerConfig& c, const Model& model, const Input& in,
                                  Output* out) {
  const real_t h = seconds(c.control_period);

  // Position layer: plan the body velocities.
  const ReferenceSample r0 =
      position_reference_and_boxes<N>(c, model, in, h, &pos_problem_, &pos_data_);
  const PositionTerms pt = position_lyapunov(c, in, r0, pos_problem_.eta_ref[0], &pos_data_);
  if (pos_sol_.valid) PositionSolver::shift(&pos_sol_);
  pos_warm_ = pos_sol_;
  out->position =
      PositionSolver::solve(pos_problem_, pos_data_, position_settings(c.mpc), &ws_, &pos_sol_);
  if (out->position.status == SolverStatus::kNumericalFailure) {
    pos_sol_.valid = false;
    vel_sol_.valid = false;
    have_vel_prediction_ = false;
    return Status::kNonFinite;
  }

  // Velocity layer: the forces that follow the plan.
  const auto& plan = pos_sol_.u;
  velocity_reference_and_box<N>(c, model, in, plan, h, &vel_problem_, &vel_data_);
  const Vec5 nu_end = vel_sol_.valid ? Vec5(vel_sol_.x[2]) : Vec5(in.nu);
  if (have_vel_prediction_) {
    vel_error_bound_ = (in.nu - vel_prediction_).cwiseAbs().cwiseMax(R(0.9) * vel_error_bound_);
  }
  const Vec5 nu_toward_plan = euler_step_toward(model, c.limits, in, plan[0], h);
  first_step_boxes(c, model, in, Vec5(R(0.5) * (in.nu + nu_end)),
                   Vec5(R(0.5) * (in.nu + nu_toward_plan)), vel_error_bound_, h, &vel_data_);
  const VelocityTerms vt = velocity_lyapunov<N>(c, model, in, plan, h, &vel_data_);
  if (vel_sol_.valid) VelocitySolver::shift(&vel_sol_);
  vel_warm_ = vel_sol_;
  out->velocity =
      VelocitySolver::solve(vel_problem_, vel_data_,
                            velocity_settings(c.mpc, out->position.qp_iterations), &ws_, &vel_sol_);
  if (out->velocity.status == SolverStatus::kNumericalFailure) {
    vel_sol_.valid = false;
    have_vel_prediction_ = false;
    return Status::kNonFinite;
  }
  vel_prediction_ = vel_sol_.x[1];
  have_vel_prediction_ = true;

  fill_output<N>(c, model, in, pt, vt, pos_sol_, vel_sol_, out);
  return Status::kOk;
}

template class HierarchicalDlmpc<static_cast<int>(kDefaultHorizon)>;

}  // namespace auv
