#include "firmware/observer/disturbance_observer.hpp"

#include <cmath>
#include <limits>

#include "firmware/core/math.hpp"
#include "firmware/observer/extended_model.hpp"

namespace auv {

ObserverCheck DisturbanceObserver::configure(const ObserverSettings& settings,
                                             const Model& nominal) {
  const ObserverCheck c = check(settings);
  if (c != ObserverCheck::kOk) return c;
  settings_ = settings;
  model_ = nominal;
  if (settings.kind == ObserverKind::kLeso) {
    const real_t w = settings.leso_bandwidth;
    k1_ = R(3) * w;
    k2_ = R(3) * w * w;
    k3_ = w * w * w;
    p1_ = p2_ = p3_ = R(1);
  } else {
    k1_ = settings.beta1;
    k2_ = settings.beta2;
    k3_ = settings.beta3;
    p1_ = settings.alpha1;
    p2_ = R(2) * settings.alpha1 - R(1);
    p3_ = R(3) * settings.alpha1 - R(2);
  }
  // The gap threshold in whole microseconds, so that exactly max_gap_periods periods is not a
  // gap in either real_t build.
  max_gap_us_ = static_cast<time_us>(static_cast<double>(settings.max_gap_periods) *
                                         static_cast<double>(settings.nav_period) * 1e6 +
                                     0.5);
  configured_ = true;
  reinitialisations_ = 0;
  max_iterations_ = 0;
  reset();
  return ObserverCheck::kOk;
}

void DisturbanceObserver::reset() {
  initialised_ = false;
  e1_ = z2_ = z3_ = Vec5::Zero();
  eta_ = Vec5::Zero();
  stamp_ = 0;
}

void DisturbanceObserver::reset(const NavSolution& nav) {
  e1_ = Vec5::Zero();
  z2_.noalias() = kinematics_J(nav.eta) * nav.nu;
  z3_ = Vec5::Zero();
  eta_ = nav.eta;
  stamp_ = nav.stamp;
  initialised_ = true;
}

// The output injections chi_k(e1) of each kind, as signed powers only: the paper's
// gamma e = |e|^(alpha1-1) e is written sign(e)|e|^alpha1 and gamma^2 e as
// sign(e)|e|^(2 alpha1 - 1), so |e|^(alpha1-1) (infinite at e = 0) is never formed.
DisturbanceObserver::Injection DisturbanceObserver::injection(real_t e) const {
  Injection j{};
  switch (settings_.kind) {
    case ObserverKind::kFftes: {  // (8)
      const real_t s1 = signed_pow(e, p1_), s2 = signed_pow(e, p2_), s3 = signed_pow(e, p3_);
      j.chi1 = s1 + e;
      j.chi2 = s2 + s1;
      j.chi3 = s3 + s2;
      break;
    }
    case ObserverKind::kFtesHomogeneous:
    case ObserverKind::kFtesThirdOrder:
      j.chi1 = signed_pow(e, p1_);
      j.chi2 = signed_pow(e, p2_);
      j.chi3 = signed_pow(e, p3_);
      break;
    case ObserverKind::kLeso:
    case ObserverKind::kNone:
      j.chi1 = j.chi2 = j.chi3 = e;
      break;
  }
  return j;
}

// g(e) = e + c1 chi1(e) + c2 chi2(e) + c3 chi3(e) is odd, continuous and strictly increasing
// (every chi_k is, since all powers are > 0 for alpha1 > 2/3), with g(e) >= e for e >= 0. So
// the root of g(e) = s is unique and lies in [0, |s|] (times sign s): a bracket that an
// Illinois (modified regula falsi) iteration shrinks superlinearly, with bisection as the
// fallback and a fixed iteration cap.
real_t DisturbanceObserver::solve_implicit(real_t s, real_t c1, real_t c2, real_t c3) {
  if (s == R(0)) return R(0);
  if (settings_.kind == ObserverKind::kLeso) return s / (R(1) + c1 + c2 + c3);  // g is linear
  const real_t t = std::fabs(s);
  auto g = [&](real_t x) {
    const Injection j = injection(x);
    return x + c1 * j.chi1 + c2 * j.chi2 + c3 * j.chi3 - t;
  };
  real_t lo = R(0), hi = t;
  real_t glo = -t, ghi = g(hi);
  real_t x = hi;
  int side = 0;
  int it = 0;
  const real_t tol = R(4) * std::numeric_limits<real_t>::epsilon();
  if (ghi > R(0)) {
    for (it = 1; it <= kMaxSolverIterations; ++it) {
      x = hi - ghi * (hi - lo) / (ghi - glo);
      if (!(x > lo && x < hi)) x = R(0.5) * (lo + hi);
      const real_t fx = g(x);
      if (fx == R(0)) break;
      if (fx > R(0)) {
        hi = x;
        ghi = fx;
        if (side == 1) glo *= R(0.5);
        side = 1;
      } else {
        lo = x;
        glo = fx;
        if (side == -1) ghi *= R(0.5);
        side = -1;
      }
      if (hi - lo <= tol * hi) {
        x = R(0.5) * (lo + hi);
        break;
      }
    }
  }
  if (it > max_iterations_) max_iterations_ = it;
  return s > R(0) ? x : -x;
}

// One backward-Euler step in the injection: with e = e1 at the end of the step,
//   z3+ = z3 - h k3 chi3(e),
//   z2+ = z2 + h (z3+ + a - k2 chi2(e)),
//   z1+ = z1 + h (z2+ - k1 chi1(e)),   e = z1+ - eta,
// which gives e + h k1 chi1(e) + h^2 k2 chi2(e) + h^3 k3 chi3(e) = s with
// s = z1 + h z2 + h^2 (z3 + a) - eta: one scalar equation per axis.
void DisturbanceObserver::step_implicit(const Vec5& eta, const Vec5& a, real_t h) {
  // Innovation the step would have without correction (angles wrapped).
  // z1 is kept as eta_ + e1_, so the measured displacement eta_ - eta is formed from two nearby
  // samples (exact in floating point when they are within a factor 2) and the innovation never
  // suffers the cancellation of z1 - eta at |eta| ~ 100 m in a float build.
  const Vec5 s = pose_error(eta_, eta) + e1_ + h * z2_ + (h * h) * (z3_ + a);
  const real_t c1 = h * k1_, c2 = h * h * k2_, c3 = h * h * h * k3_;
  for (int k = 0; k < 5; ++k) {
    const real_t e = solve_implicit(s[k], c1, c2, c3);  // e1 at the end of the step
    const Injection j = injection(e);
    z3_[k] -= h * k3_ * j.chi3;
    z2_[k] += h * (z3_[k] + a[k] - k2_ * j.chi2);
    e1_[k] = e;
  }
}

// The model terms -f(mu) mu + J M*^-1 tau over [t_k, t_k + h], explicit, at the interval's
// midpoint: the pose halfway between the two samples, and the velocity z2 + h (z3 + a0). The
// semi-implicit step leaves z2(t_k) ~ mu(t_k - h/2) (for a constant acceleration A the fixed
// point has e2 = -h A / 2), so z2 + h mu_dot ~ mu(t_k + h/2). Evaluating at the start instead
// leaves an O(h) bias in d_hat whenever the vehicle turns (docs/observer.md).
Vec5 DisturbanceObserver::model_acceleration(const Vec5& eta, const Vec5& tau, real_t h) const {
  const Vec5 pose = eta_ + R(0.5) * pose_error(eta, eta_);
  const Vec5 input = earth_acceleration(model_, pose, tau);
  if (!uses_drift()) return input;
  const Vec5 a0 = input - extended_drift(model_, pose, z2_);
  const Vec5 mu_mid = z2_ + h * (z3_ + a0);
  return input - extended_drift(model_, pose, mu_mid);
}

ObserverUpdate DisturbanceObserver::update(const NavSolution& nav, const Vec5& tau_applied) {
  if (!configured_ || settings_.kind == ObserverKind::kNone) return ObserverUpdate::kDisabled;
  if (!all_finite(nav.eta) || !all_finite(nav.nu) || !all_finite(tau_applied)) {
    return ObserverUpdate::kRejectedNonFinite;
  }
  if (std::fabs(nav.eta[kTheta]) >= R(1.5)) return ObserverUpdate::kRejectedSingular;
  if (!initialised_) {
    reset(nav);
    return ObserverUpdate::kInitialised;
  }
  if (nav.stamp <= stamp_) return ObserverUpdate::kRejectedStale;
  const real_t h = seconds(nav.stamp - stamp_);
  if (nav.stamp - stamp_ > max_gap_us_) {
    // A stale estimate must never drive the controller: start again from this measurement.
    reset(nav);
    ++reinitialisations_;
    return ObserverUpdate::kReinitialisedAfterGap;
  }

  const Vec5& eta = nav.eta;
  Vec5 a;
  if (settings_.discretisation == ObserverDiscretisation::kExplicitEuler) {
    // Textbook forward Euler: model terms at the start of the interval.
    a = earth_acceleration(model_, eta_, tau_applied);
    if (uses_drift()) a -= extended_drift(model_, eta_, z2_);
  } else {
    a = model_acceleration(eta, tau_applied, h);
  }
  if (settings_.discretisation == ObserverDiscretisation::kExplicitEuler) {
    const Vec5 e1 = pose_error(eta_, eta) + e1_;  // innovation at the start of the step
    for (int k = 0; k < 5; ++k) {
      const Injection j = injection(e1[k]);
      e1_[k] = e1[k] + h * (z2_[k] - k1_ * j.chi1);
      z2_[k] += h * (z3_[k] + a[k] - k2_ * j.chi2);
      z3_[k] -= h * k3_ * j.chi3;
    }
  } else {
    step_implicit(eta, a, h);
  }
  eta_ = eta;
  stamp_ = nav.stamp;
  if (!all_finite(e1_) || !all_finite(z2_) || !all_finite(z3_)) {
    reset(nav);
    ++reinitialisations_;
    return ObserverUpdate::kReinitialisedNonFinite;
  }
  return ObserverUpdate::kUpdated;
}

Vec5 DisturbanceObserver::d_hat() const {
  if (!initialised_ || settings_.kind == ObserverKind::kNone) return Vec5::Zero();
  // The conventional (integrator-chain) kind estimates the total disturbance d - f(mu) mu;
  // add the nominal drift back so that every kind reports the same quantity d.
  if (!uses_drift()) return z3_ + extended_drift(model_, eta_, z2_);
  return z3_;
}

Vec5 DisturbanceObserver::tau_d_hat() const {
  if (!initialised_ || settings_.kind == ObserverKind::kNone) return Vec5::Zero();
  return body_force(model_, eta_, d_hat());
}

}  // namespace auv
