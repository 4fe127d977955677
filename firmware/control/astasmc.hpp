// Scheme (c): adaptive super-twisting sliding-mode formation control (ASTASMC) [23].
//
// Consensus sliding surface per earth-frame DOF k of eta = [x y z theta psi]:
//   e_i   = sum_j a_ij [(eta_i - d_ir) - (eta_j - d_jr)] + b_i (eta_i - eta_ir)   (angles wrapped)
//   sigma = e_i' + Lambda e_i
// Adaptive-gain super-twisting (Shtessel, Taleb & Plestan, Automatica 48(5), 2012), per DOF:
//   u      = -alpha |sigma|^1/2 sign(sigma) + v
//   v'     = -(beta / 2) sign(sigma),                beta = 2 epsilon alpha
//   alpha' = omega1 sqrt(gamma1 / 2) sign(|sigma| - mu), held in [alpha_min, alpha_max]
// With deg_i = sum_j a_ij + b_i, sigma' = deg_i eta_i'' - sum_j a_ij eta_j'' - b_i eta_r'' +
// Lambda e_i'. The law asks for the earth-frame acceleration that makes sigma' = u:
//   eta_i''_cmd = (b_i eta_r'' + sum_j a_ij eta_j''_hat - Lambda e_i' + u) / deg_i
// (neighbours' accelerations are not broadcast: eta_j''_hat = 0, their effect is part of the
// perturbation the super-twisting term rejects). Mapping to body forces through the nominal
// model (g(eta) = 0 as the paper assumes, no disturbance estimate: the adaptive law is the
// scheme's only disturbance rejection):
//   nu'_cmd = J^-1(eta) (eta''_cmd - J'(eta, eta') nu),
//   tau     = M* nu'_cmd + C*(nu) nu + D*(nu) nu,   then clipped to +-tau_max.
//
// Two practical additions, both documented in docs/baselines.md: alpha is capped at alpha_max
// and |v| at v_max. Without them the adaptation and the integral term wind up during the
// saturated transient (|sigma| ~ 30 m/s cannot shrink faster than the force box allows), and
// the wound-up terms overshoot once the vehicle arrives.
#pragma once

#include "firmware/core/config.hpp"
#include "firmware/core/status.hpp"
#include "firmware/formation/formation.hpp"
#include "firmware/model/auv_model.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

struct AstasmcGains {
  Vec5 lambda;         // Lambda: slope of the sliding surface (1/s)
  Vec5 mu;             // adaptation boundary on |sigma| (m/s, rad/s)
  Vec5 alpha_init;     // alpha at start-up
  Vec5 alpha_min;      // alpha_m: floor of the adaptive gain
  Vec5 alpha_max;      // cap of the adaptive gain (anti-windup)
  Vec5 v_max;          // bound of the integral term |v| (m/s^2, rad/s^2)
  real_t omega1;       // adaptation speed omega1
  real_t gamma1;       // gamma1 in omega1 sqrt(gamma1 / 2)
  real_t epsilon;      // beta = 2 epsilon alpha
  real_t leader_gain;  // b_i (1: every AUV receives the virtual leader)
};

// The tuned defaults (docs/baselines.md gives the sweep that chose them).
AstasmcGains astasmc_gains_default();
// Positive, finite, alpha_min <= alpha_init <= alpha_max.
Status validate(const AstasmcGains& g);

// Per-DOF adaptive super-twisting state.
struct SuperTwistingState {
  Vec5 v = Vec5::Zero();
  Vec5 alpha = Vec5::Zero();
};

// One sample of the adaptive super-twisting law: returns u(sigma_k) and advances v and alpha
// by one explicit-Euler step of length h.
Vec5 super_twisting_step(const AstasmcGains& g, real_t h, const Vec5& sigma,
                         SuperTwistingState* state);

// A neighbour's state as used by the sliding surface.
struct NeighbourState {
  Vec5 eta = Vec5::Zero();      // pose estimate at the current time
  Vec5 eta_dot = Vec5::Zero();  // earth-frame rate estimate
};

// Pose and rate of a neighbour at time t from its last broadcast: the sample nearest to t
// (index n = round((t - stamp) / period), clamped to the broadcast) and the forward difference
// to the next sample (backward at the end). For a broadcast made one step ago this is the
// sender's one-step prediction of its pose and its rate of one step ago (see docs/baselines.md).
NeighbourState neighbour_state(const TrajectoryBroadcast& b, time_us t);

struct AstasmcInput {
  Vec5 eta, nu;                        // own navigation solution
  Vec5 eta_ir, eta_r_dot, eta_r_ddot;  // own reference (eta_r + d_ir) and its derivatives
  const NeighbourSet* neighbours;      // graph data (a_ij, d_ij)
  const NeighbourState* neighbour;     // state per neighbour slot (same order)
  const bool* neighbour_valid;         // false: no broadcast yet, the term is left out
};

struct AstasmcOutput {
  Vec5 tau = Vec5::Zero();      // clipped force command
  Vec5 tau_raw = Vec5::Zero();  // before clipping (for tests and diagnostics)
  Vec5 e = Vec5::Zero();        // consensus error
  Vec5 e_dot = Vec5::Zero();
  Vec5 sigma = Vec5::Zero();
  Vec5 alpha = Vec5::Zero();       // gain used this step
  Vec5 nu_dot_cmd = Vec5::Zero();  // body acceleration asked of the model
  bool saturated = false;
};

// The whole law for one vehicle; owns the super-twisting state.
class AstasmcLaw {
 public:
  Status configure(const AstasmcGains& gains, const Model& nominal, const Vec5& tau_max,
                   real_t period);
  void reset();
  Status step(const AstasmcInput& in, AstasmcOutput* out);
  const SuperTwistingState& state() const { return st_; }

 private:
  AstasmcGains g_ = astasmc_gains_default();
  Model model_{};
  Vec5 tau_max_ = Vec5::Zero();
  real_t h_ = R(0.1);
  SuperTwistingState st_{};
};

}  // namespace auv
