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
  configured_ = true;
  reinitialisations_ = 0;
  max_iterations_ = 0;
  reset();
  return ObserverCheck::kOk;
}

void DisturbanceObserver::reset() {
  initialised_ = false;
  z1_ = z2_ = z3_ = Vec5::Zero();
  eta_ = Vec5::Zero();
  stamp_ = 0;
}

void DisturbanceObserver::reset(const NavSolution& nav) {
  z1_ = nav.eta;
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
  if (h > settings_.max_gap_periods * settings_.nav_period) {
    // A stale estimate must never drive the controller: start again from this measurement.
    reset(nav);
    ++reinitialisations_;
    return ObserverUpdate::kReinitialisedAfterGap;
  }

  const Vec5& eta = nav.eta;
  // Model terms, explicit: evaluated at the current estimate and the measured pose.
  Vec5 a = earth_acceleration(model_, eta, tau_applied);
  if (uses_drift()) a -= extended_drift(model_, eta, z2_);
  // Innovation the step would have without correction (angles wrapped).
  const Vec5 s = pose_error(z1_ + h * z2_ + (h * h) * (z3_ + a), eta);
  const real_t c1 = h * k1_, c2 = h * h * k2_, c3 = h * h * h * k3_;
  for (int k = 0; k < 5; ++k) {
    const real_t e = solve_implicit(s[k], c1, c2, c3);  // e1 at the end of the step
    const Injection j = injection(e);
    z3_[k] -= h * k3_ * j.chi3;
    z2_[k] += h * (z3_[k] + a[k] - k2_ * j.chi2);
    z1_[k] = eta[k] + e;
  }
  z1_[kTheta] = wrap_angle(z1_[kTheta]);
  z1_[kPsi] = wrap_angle(z1_[kPsi]);
  eta_ = eta;
  stamp_ = nav.stamp;
  if (!all_finite(z1_) || !all_finite(z2_) || !all_finite(z3_)) {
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
