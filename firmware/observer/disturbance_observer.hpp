// Extended state observer of the lumped disturbance, one per vehicle (paper Section 4.1).
//
// Extended state (7): z1 = eta, z2 = mu = eta_dot, z3 = d = J M*^-1 tau_d (earth frame).
// One class runs every kind of ObserverKind; the kinds differ only in the output-injection
// functions chi_k(e1) and in whether the nominal drift f(mu) mu is used (docs/observer.md):
//
//   z1_dot = z2 - k1 chi1(e1)
//   z2_dot = z3 - k2 chi2(e1) - f(z2) z2 + J M*^-1 tau
//   z3_dot =    - k3 chi3(e1),                          e1 = z1_hat - eta (measured)
//
// Discretisation: implicit (backward) Euler in the output injection, explicit in the model
// terms, one step per navigation sample with the measured sample interval. The implicit
// equation reduces to one strictly increasing odd scalar equation per axis,
//   e + h k1 chi1(e) + h^2 k2 chi2(e) + h^3 k3 chi3(e) = s,
// solved by a bracketed Illinois iteration with a fixed cap. This is stable for any gain at
// any sample rate (the linear part is backward Euler) and does not chatter at e1 = 0, where
// the fractional injections have infinite slope (docs/observer.md has the argument).
//
// Fixed-size, heap-free, no exceptions. Fractional powers are only ever signed powers.
#pragma once

#include <cstdint>

#include "firmware/core/config.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/auv_model.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/observer/observer_settings.hpp"

namespace auv {

// What one update() did.
enum class ObserverUpdate : std::uint8_t {
  kUpdated = 0,             // one observer step over the measured sample interval
  kInitialised,             // first sample after configure()/reset(): z1 = eta, z2 = J nu, z3 = 0
  kReinitialisedAfterGap,   // interval > max_gap_periods * nav_period: re-initialised
  kReinitialisedNonFinite,  // the step produced NaN/Inf (cannot happen with checked settings)
  kRejectedStale,           // stamp not after the previous sample: ignored
  kRejectedNonFinite,       // NaN/Inf in the sample or the force: ignored
  kRejectedSingular,        // |theta| >= 1.5 rad, J not usable: ignored
  kDisabled,                // kind none or not configured: nothing to do
};

class DisturbanceObserver {
 public:
  // Iteration cap of the per-axis implicit solve (bisection alone would need <= 64 in double).
  static constexpr int kMaxSolverIterations = 64;

  // Checks the settings (see check()), stores them and the nominal model, clears the state.
  ObserverCheck configure(const ObserverSettings& settings, const Model& nominal);

  // Forgets the estimate: the next update() initialises from its measurement.
  void reset();
  // Re-initialises from a measurement: z1 = eta, z2 = J(eta) nu, z3 = 0.
  void reset(const NavSolution& nav);

  // One navigation sample and the force actually applied since the previous sample.
  ObserverUpdate update(const NavSolution& nav, const Vec5& tau_applied);

  // Earth-frame lumped disturbance estimate d_hat (m/s^2, rad/s^2); zero if not initialised.
  Vec5 d_hat() const;
  // Body-frame lumped force estimate tau_d_hat = M* J^-1(eta) d_hat (N, N m).
  Vec5 tau_d_hat() const;

  bool initialised() const { return initialised_; }
  ObserverKind kind() const { return settings_.kind; }
  // z1_hat = eta (last sample) + e1 (angles wrapped).
  Vec5 z1() const {
    Vec5 z = eta_ + e1_;
    z[kTheta] = wrap_angle(z[kTheta]);
    z[kPsi] = wrap_angle(z[kPsi]);
    return z;
  }
  const Vec5& e1() const { return e1_; }
  const Vec5& z2() const { return z2_; }
  const Vec5& z3() const { return z3_; }
  // Counters: re-initialisations after gaps / non-finite steps, and the solver's worst case.
  std::uint32_t reinitialisations() const { return reinitialisations_; }
  int max_solver_iterations() const { return max_iterations_; }

 private:
  struct Injection {
    real_t chi1, chi2, chi3;
  };
  Injection injection(real_t e) const;
  // Solves e + c1 chi1(e) + c2 chi2(e) + c3 chi3(e) = s for e.
  real_t solve_implicit(real_t s, real_t c1, real_t c2, real_t c3);
  void step_implicit(const Vec5& eta, const Vec5& a, real_t h);
  Vec5 model_acceleration(const Vec5& eta, const Vec5& tau, real_t h) const;
  bool uses_drift() const { return settings_.kind != ObserverKind::kFtesHomogeneous; }

  ObserverSettings settings_{};
  Model model_{};
  bool configured_ = false;
  bool initialised_ = false;
  real_t k1_ = 0, k2_ = 0, k3_ = 0;  // injection gains (beta_k or the LESO's 3w, 3w^2, w^3)
  real_t p1_ = 1, p2_ = 1, p3_ = 1;  // alpha1, 2 alpha1 - 1, 3 alpha1 - 2
  // z1 is stored as the residual e1 = z1_hat - eta against the last accepted sample eta_.
  Vec5 e1_ = Vec5::Zero(), z2_ = Vec5::Zero(), z3_ = Vec5::Zero();
  Vec5 eta_ = Vec5::Zero();  // pose of the last accepted sample (also for J in tau_d_hat)
  time_us max_gap_us_ = 0;
  time_us stamp_ = 0;
  std::uint32_t reinitialisations_ = 0;
  int max_iterations_ = 0;
};

}  // namespace auv
