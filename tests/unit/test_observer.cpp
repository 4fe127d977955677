// The disturbance observers (firmware/observer): convergence on the extended model (7), the
// discretisation at 50 Hz, numerical safety at e1 = 0, noise, gain checks, reset behaviour,
// closed-loop agreement with the simulator's truth, and no heap use. docs/observer.md.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "firmware/control/formation_controller.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "firmware/observer/disturbance_observer.hpp"
#include "firmware/observer/extended_model.hpp"
#include "sim_host/runner/rng.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "tests/support/extended_model_sim.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;

namespace {

const Model kModel = nominal_model(vehicle_params_set_a());
constexpr double kNavPeriod = 0.02;  // 50 Hz, the default navigation rate

// A smooth body-frame disturbance of the size of the paper's lumped force in steady tracking
// (~10-20 N; the pitch bias is zero so that the open-loop test vehicle keeps theta small).
test::SmoothDisturbance test_disturbance(real_t rate) {
  test::SmoothDisturbance d;
  d.rate = rate;
  d.bias << R(2), R(1), R(1), R(0), R(0.5);
  d.amplitude << R(20), R(12), R(12), R(4), R(4);
  d.phase << R(0), R(1), R(2), R(3), R(4);
  return d;
}

// Constant thrust and yaw moment (~0.25 m/s; the vehicle stays within ~70 m of the origin, which
// matters for the float build's position resolution), pitch held by a PD law so the
// vehicle stays far from the J singularity; the force is what the observer is told was applied.
// Without `turning` the heading is held too (psi = 0.3), so that the earth-frame d changes only
// through the disturbance itself and its derivative bound scales with the disturbance's rate.
Vec5 test_force(const NavSolution& n, bool turning = true) {
  Vec5 tau;
  tau << R(20), R(0), R(5), R(0), R(3);
  tau[kTheta] = R(-200) * n.eta[kTheta] - R(100) * n.nu[kQ];
  if (!turning) tau[kPsi] = R(-200) * (n.eta[kPsi] - R(0.3)) - R(100) * n.nu[kR];
  return tau;
}

struct OpenLoopResult {
  double enter_time = -1;  // first t after which ||e3|| <= band for the rest of the run
  double ultimate = 0;     // max ||e3|| over [t_ultimate, t_end]
  double rms_early = 0;    // RMS over [100, t_end/2), for the noise test
  double rms_late = 0;     // RMS over [t_end/2, t_end]
  double max_after_100 = 0;
  bool finite = true;
  double sigma_bar = 0;  // max |d_dot| of the truth (finite differences), for the bounds
};

// Runs observer kind/settings against the truth of model (7) for `duration` s at 50 Hz.
OpenLoopResult run_open_loop(const ObserverSettings& s, real_t rate, double duration, double band,
                             double t_ultimate, const Vec5& eta_noise = Vec5::Zero(),
                             bool turning = true) {
  Vec5 eta0, nu0;
  eta0 << R(0), R(0), R(-10), R(0.05), R(0.3);
  nu0 << R(0.3), R(0), R(0), R(0), R(0);
  test::ExtendedModelTruth truth(kModel, test_disturbance(rate), eta0, nu0);
  DisturbanceObserver obs;
  REQUIRE(obs.configure(s, kModel) == ObserverCheck::kOk);
  sim::Rng rng(5);
  auto sample = [&]() {
    NavSolution n = truth.nav();
    for (int a = 0; a < 5; ++a) n.eta[a] += eta_noise[a] * static_cast<real_t>(rng.normal());
    return n;
  };
  Vec5 tau = test_force(truth.nav(), turning);
  REQUIRE(obs.update(sample(), tau) == ObserverUpdate::kInitialised);
  OpenLoopResult r;
  double last_out = 0;
  double s1 = 0, s2 = 0;
  int c1 = 0, c2 = 0;
  Vec5 d_prev = truth.d();
  const int steps = static_cast<int>(std::lround(duration / kNavPeriod));
  for (int k = 1; k <= steps; ++k) {
    truth.advance(kNavPeriod, tau, 10);
    const NavSolution n = sample();
    ObserverUpdate u;
    {
      test::NoHeapScope guard;
      u = obs.update(n, tau);
    }
    REQUIRE(u == ObserverUpdate::kUpdated);
    tau = test_force(truth.nav(), turning);
    const Vec5 d = truth.d();
    r.sigma_bar =
        std::max(r.sigma_bar, static_cast<double>((d - d_prev).cwiseAbs().maxCoeff()) / kNavPeriod);
    d_prev = d;
    const Vec5 dh = obs.d_hat();
    if (!all_finite(dh) || !all_finite(obs.tau_d_hat())) r.finite = false;
    const double e = static_cast<double>((dh - d).norm());
    const double t = truth.t();
    if (!(e <= band)) last_out = t;
    if (t >= t_ultimate) r.ultimate = std::max(r.ultimate, e);
    if (t >= 100) r.max_after_100 = std::max(r.max_after_100, e);
    if (t >= 100 && t < duration / 2) {
      s1 += e * e;
      ++c1;
    } else if (t >= duration / 2) {
      s2 += e * e;
      ++c2;
    }
  }
  r.enter_time = last_out < duration - 1 ? last_out : -1;
  r.rms_early = c1 > 0 ? std::sqrt(s1 / c1) : 0;
  r.rms_late = c2 > 0 ? std::sqrt(s2 / c2) : 0;
  return r;
}

ObserverSettings settings(ObserverKind k) {
  ObserverSettings s;
  s.kind = k;
  return s;
}

}  // namespace

TEST_CASE("extended model: f(mu) mu and J M^-1 reproduce eta_ddot of the body dynamics") {
  // eta_ddot = J nu_dot + J_dot nu must equal -f(mu) mu + J M^-1 (tau + tau_d), (6).
  sim::Rng rng(3);
  for (int n = 0; n < 200; ++n) {
    Vec5 eta, nu, force;
    for (int k = 0; k < 5; ++k) {
      eta[k] = static_cast<real_t>(rng.uniform(-3, 3));
      nu[k] = static_cast<real_t>(rng.uniform(-1, 1));
      force[k] = static_cast<real_t>(rng.uniform(-300, 300));
    }
    eta[kTheta] = static_cast<real_t>(rng.uniform(-1.0, 1.0));
    const Vec5 mu = kinematics_J(eta) * nu;
    const Vec5 direct =
        kinematics_J(eta) * kModel.nu_dot(eta, nu, force) + kinematics_J_dot(eta, mu) * nu;
    const Vec5 via7 = -extended_drift(kModel, eta, mu) + earth_acceleration(kModel, eta, force);
    // Both sides are O(|force|/m + |nu|^2 d_q/m) ~ 3; relative rounding of a few operations.
    REQUIRE((direct - via7).cwiseAbs().maxCoeff() <=
            1e3 * static_cast<double>(std::numeric_limits<real_t>::epsilon()) * 10);
    // tau_d_hat = M J^-1 d inverts d = J M^-1 tau_d.
    const Vec5 back = body_force(kModel, eta, earth_acceleration(kModel, eta, force));
    REQUIRE((back - force).cwiseAbs().maxCoeff() <=
            1e3 * static_cast<double>(std::numeric_limits<real_t>::epsilon()) * 300);
  }
}

TEST_CASE("FFTESO on model (7): enters a small band in finite time, band shrinks with sigma") {
  const ObserverSettings s = settings(ObserverKind::kFftes);
  // rate 0.2 vs 0.05 rad/s: the disturbance's derivative bound sigma_bar shrinks 4x.
  const OpenLoopResult fast = run_open_loop(s, R(0.2), 300, 2e-3, 150, Vec5::Zero(), false);
  const OpenLoopResult slow = run_open_loop(s, R(0.05), 300, 2e-3, 150, Vec5::Zero(), false);
  INFO("fast: enter " << fast.enter_time << " s, ultimate " << fast.ultimate << ", sigma_bar "
                      << fast.sigma_bar);
  INFO("slow: enter " << slow.enter_time << " s, ultimate " << slow.ultimate << ", sigma_bar "
                      << slow.sigma_bar);
  REQUIRE(fast.finite);
  REQUIRE(slow.finite);
  // The band: the lag bound of the linear part of (9), whose steady error for a disturbance
  // ramp sigma is e3 = (beta2 / beta3) sigma; the fractional terms only add gain near e1 = 0,
  // so the FFTESO must enter it, in finite time (a few time constants of the slowest linear
  // gain, 1/beta3 = 5 s), and stay in it.
  const double ratio = static_cast<double>(s.beta2 / s.beta3);
  const OpenLoopResult fast_b =
      run_open_loop(s, R(0.2), 300, ratio * fast.sigma_bar, 150, Vec5::Zero(), false);
  const OpenLoopResult slow_b =
      run_open_loop(s, R(0.05), 300, ratio * slow.sigma_bar, 150, Vec5::Zero(), false);
  INFO("band fast " << ratio * fast.sigma_bar << " entered at " << fast_b.enter_time
                    << " s; band slow " << ratio * slow.sigma_bar << " entered at "
                    << slow_b.enter_time << " s");
  REQUIRE(fast_b.enter_time >= 0);
  REQUIRE(fast_b.enter_time < 20);
  REQUIRE(slow_b.enter_time >= 0);
  REQUIRE(slow_b.enter_time < 20);
  // The band shrinks with sigma_bar: the derivative bound falls ~4x; the ultimate error falls
  // linearly (4x) in the linear regime and faster in the homogeneous one (e3 ~ sigma^2 for
  // alpha1 = 0.75 by homogeneity), minus the sigma-independent floors (O(h) discretisation;
  // in the float build the position resolution, docs/observer.md): at least 2x.
  REQUIRE(slow.sigma_bar < fast.sigma_bar / 3);
  REQUIRE(slow.ultimate < fast.ultimate / 2);
  // And small in absolute terms for the slow case: 2e-3 m/s^2 is 0.4 N on the surge mass.
  REQUIRE(slow.enter_time >= 0);
  REQUIRE(slow.enter_time < 20);
}

TEST_CASE("implicit injection stays stable and accurate at 50 Hz with 10x gains") {
  for (int scaling = 0; scaling < 2; ++scaling) {
    ObserverSettings s = settings(ObserverKind::kFftes);
    if (scaling == 0) {  // every beta_k x10
      s.beta1 *= R(10);
      s.beta2 *= R(10);
      s.beta3 *= R(10);
    } else {  // bandwidth x10: beta_k x 10^k (poles of the linear part x10)
      s.beta1 *= R(10);
      s.beta2 *= R(100);
      s.beta3 *= R(1000);
    }
    REQUIRE(check(s) == ObserverCheck::kOk);
    // Band 2e-3 m/s^2 (0.4 N on the surge mass), above the float build's resolution floor at
    // the paper's gains (~4e-4 m/s^2, docs/observer.md). With the bandwidth x10 the float
    // build's floor is larger: a float NavSolution resolves eta to q ~ 70 m x 2^-24 = 4e-6 m,
    // and the injection gains into z3 grow 1000x, so the resolution floor (not the stability
    // of the scheme) sets the band there: 1e-2 m/s^2 (2 N) for that one float case. This is a
    // documented limitation of high-gain observers on float navigation data.
    const bool float_build = sizeof(real_t) == sizeof(float);
    const double band = (float_build && scaling == 1) ? 1e-2 : 2e-3;
    const OpenLoopResult r = run_open_loop(s, R(0.2), 300, band, 150);
    const OpenLoopResult paper =
        run_open_loop(settings(ObserverKind::kFftes), R(0.2), 300, band, 150);
    INFO("scaling " << scaling << ": enter " << r.enter_time << " ultimate " << r.ultimate
                    << " (paper gains " << paper.ultimate << ")");
    REQUIRE(r.finite);
    REQUIRE(r.enter_time >= 0);
    REQUIRE(r.enter_time < 20);
    // Higher gain, same sigma: the lag error can only fall (plus the same O(h) floor).
    REQUIRE(r.ultimate <= paper.ultimate);

    // The same gains with forward Euler: the fractional injections' infinite slope at e1 = 0
    // gives a limit cycle of size ~ h beta3 (h beta1)^(p3/(1-alpha1)) in z3 (docs/observer.md);
    // with the bandwidth x10 that is ~0.6 m/s^2, far outside the band.
    if (scaling == 1) {
      s.discretisation = ObserverDiscretisation::kExplicitEuler;
      const OpenLoopResult ex = run_open_loop(s, R(0.2), 300, 2e-3, 150);
      INFO("explicit Euler, bandwidth x10: ultimate " << ex.ultimate);
      REQUIRE(ex.ultimate > 100 * r.ultimate);
    }
  }
}

TEST_CASE("e1 = 0 exactly and denormal-sized errors give no NaN or Inf (every kind)") {
  for (ObserverKind k : kAllObserverKinds) {
    DisturbanceObserver obs;
    REQUIRE(obs.configure(settings(k), kModel) == ObserverCheck::kOk);
    // At rest at the origin with no force: z1 = eta, z2 = 0, z3 = 0 is an exact fixed point,
    // so e1 = 0 exactly at every step and the estimate must stay exactly zero.
    NavSolution n;
    n.stamp = 1000000;
    obs.update(n, Vec5::Zero());
    for (int i = 1; i <= 50; ++i) {
      n.stamp += 20000;
      test::NoHeapScope guard;
      obs.update(n, Vec5::Zero());
    }
    REQUIRE(obs.d_hat().cwiseAbs().maxCoeff() == R(0));
    REQUIRE(obs.tau_d_hat().cwiseAbs().maxCoeff() == R(0));
    REQUIRE(obs.z1().cwiseAbs().maxCoeff() == R(0));
    // Measurements a denormal away from the estimate, alternating in sign and size.
    const real_t tiny[] = {std::numeric_limits<real_t>::denorm_min(),
                           std::numeric_limits<real_t>::min() / R(3),
                           std::numeric_limits<real_t>::min(), R(0)};
    for (int i = 0; i < 400; ++i) {
      n.stamp += 20000;
      for (int a = 0; a < 5; ++a) {
        const real_t v = tiny[(i + a) % 4];
        n.eta[a] = ((i + a) % 2 == 0) ? v : -v;
      }
      ObserverUpdate u;
      {
        test::NoHeapScope guard;
        u = obs.update(n, Vec5::Zero());
      }
      REQUIRE(u ==
              (k == ObserverKind::kNone ? ObserverUpdate::kDisabled : ObserverUpdate::kUpdated));
      REQUIRE(all_finite(obs.z1()));
      REQUIRE(all_finite(obs.z2()));
      REQUIRE(all_finite(obs.z3()));
      REQUIRE(all_finite(obs.tau_d_hat()));
    }
    // The signed power itself at 0 and at denormals.
    for (real_t v : tiny) {
      for (real_t p : {R(0.25), R(0.5), R(0.75)}) {
        REQUIRE(std::isfinite(signed_pow(v, p)));
        REQUIRE(std::isfinite(signed_pow(-v, p)));
      }
    }
  }
}

TEST_CASE("white navigation noise (0.05 m, 0.01 rad) for 1000 s: the estimate stays bounded") {
  Vec5 noise;
  noise << R(0.05), R(0.05), R(0.05), R(0.01), R(0.01);
  for (ObserverKind k : {ObserverKind::kFftes, ObserverKind::kFtesHomogeneous,
                         ObserverKind::kFtesThirdOrder, ObserverKind::kLeso}) {
    const OpenLoopResult r = run_open_loop(settings(k), R(0.05), 1000, 1e9, 100, noise);
    INFO(observer_kind_name(k) << ": rms [100,500) " << r.rms_early << ", rms [500,1000] "
                               << r.rms_late << ", max " << r.max_after_100);
    REQUIRE(r.finite);
    // Stationary, not drifting: the two halves' RMS agree. The error's correlation time is a
    // few seconds, so each 400-500 s window holds >= ~100 independent samples and the RMS
    // estimate scatters by ~1/sqrt(2*100) = 7 %; 25 % is > 3 sigma.
    REQUIRE(r.rms_late <= 1.25 * r.rms_early);
    REQUIRE(r.rms_late >= 0.8 * r.rms_early);
    // No bursts: a Gaussian-like stationary error does not reach 10 RMS in 45000 samples.
    REQUIRE(r.max_after_100 <= 10 * r.rms_late);
    // Small against the actuators: 0.1 m/s^2 is 21 N on the 215 kg surge mass (4 % of 500 N).
    REQUIRE(r.rms_late <= 0.1);
  }
}

TEST_CASE("gain checks reject each violated condition with a message naming it") {
  struct Case {
    ObserverSettings s;
    ObserverCheck expect;
    const char* names;
  };
  ObserverSettings b1 = settings(ObserverKind::kFftes), b2 = b1, b3 = b1, a_lo = b1, a_hi = b1,
                   cond = b1, nan = b1, leso = settings(ObserverKind::kLeso), per = b1, gap = b1;
  b1.beta1 = R(0);
  b2.beta2 = R(-0.7);
  b3.beta3 = R(0);
  a_lo.alpha1 = R(2) / R(3);  // open interval: 2/3 itself is rejected
  a_hi.alpha1 = R(1);
  cond.beta3 = R(2) * cond.alpha1 * cond.beta1 * cond.beta2;  // equality violates "<"
  nan.beta2 = std::numeric_limits<real_t>::quiet_NaN();
  leso.leso_bandwidth = R(0);
  per.nav_period = R(0);
  gap.max_gap_periods = R(0.5);
  const Case cases[] = {
      {b1, ObserverCheck::kBeta1NotPositive, "beta1"},
      {b2, ObserverCheck::kBeta2NotPositive, "beta2"},
      {b3, ObserverCheck::kBeta3NotPositive, "beta3"},
      {a_lo, ObserverCheck::kAlpha1OutOfRange, "alpha1"},
      {a_hi, ObserverCheck::kAlpha1OutOfRange, "alpha1"},
      {cond, ObserverCheck::kBeta3TooLarge, "2 alpha1 beta1 beta2"},
      {nan, ObserverCheck::kNonFinite, "finite"},
      {leso, ObserverCheck::kLesoBandwidthNotPositive, "leso_bandwidth"},
      {per, ObserverCheck::kNavPeriodNotPositive, "nav_period"},
      {gap, ObserverCheck::kGapTooShort, "max_gap_periods"},
  };
  for (const Case& c : cases) {
    REQUIRE(check(c.s) == c.expect);
    REQUIRE(std::string(to_string(c.expect)).find(c.names) != std::string::npos);
    DisturbanceObserver obs;
    REQUIRE(obs.configure(c.s, kModel) == c.expect);
    REQUIRE(obs.tau_d_hat() == Vec5::Zero());
  }
  // The three homogeneous/FTESO kinds share the checks; kind none accepts anything.
  for (ObserverKind k : {ObserverKind::kFtesHomogeneous, ObserverKind::kFtesThirdOrder}) {
    ObserverSettings s = cond;
    s.kind = k;
    REQUIRE(check(s) == ObserverCheck::kBeta3TooLarge);
  }
  ObserverSettings none = b1;
  none.kind = ObserverKind::kNone;
  REQUIRE(check(none) == ObserverCheck::kOk);
  REQUIRE(check(settings(ObserverKind::kFftes)) == ObserverCheck::kOk);  // Table 2
}

TEST_CASE("reset: initialisation from a measurement, gaps, stale and bad samples") {
  DisturbanceObserver obs;
  REQUIRE(obs.configure(settings(ObserverKind::kFftes), kModel) == ObserverCheck::kOk);
  REQUIRE_FALSE(obs.initialised());
  REQUIRE(obs.tau_d_hat() == Vec5::Zero());

  Vec5 eta0, nu0;
  eta0 << R(3), R(-2), R(-10), R(0.1), R(1.0);
  nu0 << R(0.5), R(0.1), R(0.05), R(0.01), R(0.05);
  test::ExtendedModelTruth truth(kModel, test_disturbance(R(0.1)), eta0, nu0);
  Vec5 tau = test_force(truth.nav());
  REQUIRE(obs.update(truth.nav(), tau) == ObserverUpdate::kInitialised);
  REQUIRE(obs.e1() == Vec5::Zero());  // z1 = eta (up to the angle wrap's rounding)
  REQUIRE((obs.z1() - truth.eta()).cwiseAbs().maxCoeff() <=
          4 * std::numeric_limits<real_t>::epsilon());
  REQUIRE((obs.z2() - kinematics_J(truth.eta()) * truth.nu()).cwiseAbs().maxCoeff() == R(0));
  REQUIRE(obs.z3() == Vec5::Zero());
  for (int k = 0; k < 500; ++k) {
    truth.advance(kNavPeriod, tau, 10);
    REQUIRE(obs.update(truth.nav(), tau) == ObserverUpdate::kUpdated);
    tau = test_force(truth.nav());
  }
  REQUIRE(obs.z3().norm() > R(0.01));  // it has learnt a disturbance of ~0.03 m/s^2
  const Vec5 z3 = obs.z3();

  // Stale (same stamp) and non-finite samples are ignored; the estimate is kept.
  REQUIRE(obs.update(truth.nav(), tau) == ObserverUpdate::kRejectedStale);
  NavSolution bad = truth.nav();
  bad.stamp += 20000;
  bad.eta[kX] = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(obs.update(bad, tau) == ObserverUpdate::kRejectedNonFinite);
  REQUIRE(obs.z3() == z3);

  // A dropout longer than max_gap_periods (5) nav periods: re-initialised, not integrated.
  truth.advance(6 * kNavPeriod, tau, 60);
  REQUIRE(obs.update(truth.nav(), tau) == ObserverUpdate::kReinitialisedAfterGap);
  REQUIRE(obs.reinitialisations() == 1u);
  REQUIRE(obs.e1() == Vec5::Zero());
  REQUIRE(obs.z3() == Vec5::Zero());
  // A gap of exactly 5 periods is still integrated.
  truth.advance(5 * kNavPeriod, tau, 50);
  REQUIRE(obs.update(truth.nav(), tau) == ObserverUpdate::kUpdated);

  // Explicit reset forgets everything; reset(nav) re-initialises.
  obs.reset();
  REQUIRE_FALSE(obs.initialised());
  REQUIRE(obs.tau_d_hat() == Vec5::Zero());
  obs.reset(truth.nav());
  REQUIRE(obs.initialised());
  REQUIRE(obs.z3() == Vec5::Zero());
}

namespace {

sim::Scenario paper_scenario() {
  return sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
}

}  // namespace

TEST_CASE("FormationController: observer kind none gives zero, reset clears, no heap") {
  const sim::Scenario s = paper_scenario();
  for (ObserverKind k : {ObserverKind::kNone, ObserverKind::kFftes}) {
    ControllerConfig c = sim::controller_config(s, 0);
    c.observer_kind = k;
    FormationController fc;
    REQUIRE(fc.configure(c) == Status::kOk);
    NavSolution n;
    n.eta = s.vehicles[0].eta0.cast<real_t>();
    Vec5 tau;
    tau << R(100), R(-50), R(20), R(5), R(-5);
    ControlOutput out;
    for (int i = 0; i < 100; ++i) {
      n.stamp = static_cast<time_us>(i) * 20000;
      n.eta[kX] += R(0.01);  // moving faster than the initial estimate says: a "disturbance"
      Status nav_status, step_status = Status::kOk;
      {
        test::NoHeapScope guard;
        nav_status = fc.on_nav(n);
        fc.on_applied_force(tau);
        if (i % 5 == 0) step_status = fc.step(n.stamp, &out);
      }
      REQUIRE(nav_status == Status::kOk);
      REQUIRE(step_status == Status::kOk);
    }
    REQUIRE(fc.step(n.stamp, &out) == Status::kOk);  // the estimate after the last sample
    if (k == ObserverKind::kNone) {
      REQUIRE(out.diag.tau_disturbance == Vec5::Zero());
    } else {
      REQUIRE(out.diag.tau_disturbance.norm() > R(0));
      REQUIRE(out.diag.tau_disturbance == fc.observer().tau_d_hat());
      REQUIRE(out.diag.d_hat == fc.observer().d_hat());
    }
    fc.reset();
    REQUIRE_FALSE(fc.observer().initialised());
    REQUIRE(fc.observer().tau_d_hat() == Vec5::Zero());
  }
  // A configuration with a violated gain condition is rejected by the controller.
  ControllerConfig bad = sim::controller_config(s, 0);
  bad.observer.beta3 = R(10);
  FormationController fc;
  REQUIRE(fc.configure(bad) == Status::kInvalidArgument);
  REQUIRE(check(observer_settings(bad)) == ObserverCheck::kBeta3TooLarge);
}

TEST_CASE("closed loop: tau_d_hat agrees with the simulator's true lumped force") {
  // Paper scenario with the smooth part of (26) only: the sign(nu) bias terms jump whenever a
  // velocity crosses zero, which no continuous observer follows (their effect is in the
  // Figure 4 table, docs/observer.md). Model error 15 %, restoring moment, sinusoids kept.
  sim::Scenario s = paper_scenario();
  s.disturbance.bias.setZero();
  s.controller.observer_kind = ObserverKind::kFftes;
  const sim::RunLog log = sim::run_sil(s);
  const double beta2 = static_cast<double>(s.controller.observer.beta2),
               beta3 = static_cast<double>(s.controller.observer.beta3);
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    // sigma_bar per component: the truth's own largest rate after the transient.
    sim::Vec5d rate = sim::Vec5d::Zero(), err = sim::Vec5d::Zero();
    for (std::size_t k = 1; k < log.t.size(); ++k) {
      if (log.t[k] < 60) continue;
      const auto& v = log.steps[k][i];
      const double dt = log.t[k] - log.t[k - 1];
      rate = rate.cwiseMax((v.tau_d_true - log.steps[k - 1][i].tau_d_true).cwiseAbs() / dt);
      err = err.cwiseMax((v.diag.tau_disturbance.cast<double>() - v.tau_d_true).cwiseAbs());
    }
    INFO("AUV " << i + 1 << ": max error " << err.transpose() << "; truth rate "
                << rate.transpose());
    // After the transient (t >= 60 s; before it the saturated +-500 N inputs make the lumped
    // force jump by Delta M M^-1 Delta tau ~ 0.18 x 1000 N per step), the error is within the
    // linear-part lag bound (beta2 / beta3) sigma_bar of (9) per component, plus 1e-3 N for
    // the float build's resolution of tau (~500 N x 1.2e-7 x a few operations).
    for (int a = 0; a < 5; ++a) REQUIRE(err[a] <= (beta2 / beta3) * rate[a] + 1e-3);
  }
}

TEST_CASE("scenario: observer.kind is optional, strict, and reaches the controller") {
  const sim::Scenario paper = paper_scenario();
  REQUIRE(paper.controller.observer_kind == ObserverKind::kFftes);
  REQUIRE(sim::controller_config(paper, 0).observer_kind == ObserverKind::kFftes);

  std::ifstream in(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  const std::string anchor = "[observer]";
  const std::size_t at = text.find(anchor);
  REQUIRE(at != std::string::npos);
  auto with = [&](const std::string& line) {
    std::string t = text;
    t.insert(at + anchor.size(), "\n" + line);
    const std::string path = "/tmp/auv_test_observer_" + std::to_string(line.size()) + ".toml";
    std::ofstream(path) << t;
    return path;
  };
  const sim::Scenario leso = sim::load_scenario(with("kind = \"leso\"\nleso_bandwidth = 2.5"));
  REQUIRE(sim::controller_config(leso, 0).observer_kind == ObserverKind::kLeso);
  REQUIRE(sim::controller_config(leso, 0).leso_bandwidth == R(2.5));
  try {
    sim::load_scenario(with("kind = \"fftes0\""));
    FAIL("unknown observer kind accepted");
  } catch (const sim::ScenarioError& e) {
    const std::string what = e.what();
    REQUIRE(what.find("observer.kind") != std::string::npos);
    REQUIRE(what.find(kObserverKindNames) != std::string::npos);
  }
  try {
    sim::load_scenario(with("knd = \"fftes\""));
    FAIL("misspelt key accepted");
  } catch (const sim::ScenarioError& e) {
    REQUIRE(std::string(e.what()).find("observer.knd") != std::string::npos);
  }
}

TEST_CASE("auv_observers prints its table even when plotting fails") {
  const std::string exe =
      std::string(AUV_SIL_EXE).substr(0, std::string(AUV_SIL_EXE).rfind('/')) + "/auv_observers";
  const std::string out = "/tmp/auv_test_observers_out";
  const std::string cmd = "'" + exe + "' --duration 20 --kinds fftes,leso --out " + out +
                          " --python /nonexistent/python3 > " + out + ".txt 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(out + ".txt");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  INFO(text);
  REQUIRE(text.find("warning: plotting failed") != std::string::npos);
  REQUIRE(text.find("t_band") != std::string::npos);
  REQUIRE(text.find("  fftes ") != std::string::npos);
  REQUIRE(text.find("  leso ") != std::string::npos);
  std::ifstream csv(out + "/backstepping/observer_errors.csv");
  std::string header;
  std::getline(csv, header);
  REQUIRE(header ==
          "t,fftes_auv1,fftes_auv2,fftes_auv3,fftes_auv4,leso_auv1,leso_auv2,leso_auv3,"
          "leso_auv4");
}

TEST_CASE("FFTESO vs its stand-in baselines with an initial estimate error (model (7))") {
  // The paper's claim for the added terms: faster convergence. They add gain mainly while
  // |e1| is large, so the comparison starts the observers from a position estimate that is
  // off by `offset` in x, y and z (the firmware itself resets from the measurement). Band 0.01
  // as in Figure 4 (docs/metrics.md). Printed: `test_observer "FFTESO vs*" -s | grep offset`.
  for (double offset : {0.5, 2.0, 5.0}) {
    double t_band[3] = {0, 0, 0}, peak[3] = {0, 0, 0};
    const ObserverKind kinds[3] = {ObserverKind::kFftes, ObserverKind::kFtesThirdOrder,
                                   ObserverKind::kFtesHomogeneous};
    for (int o = 0; o < 3; ++o) {
      Vec5 eta0, nu0;
      eta0 << R(0), R(0), R(-10), R(0.05), R(0.3);
      nu0 << R(0.3), R(0), R(0), R(0), R(0);
      test::ExtendedModelTruth truth(kModel, test_disturbance(R(0.05)), eta0, nu0);
      DisturbanceObserver obs;
      REQUIRE(obs.configure(settings(kinds[o]), kModel) == ObserverCheck::kOk);
      NavSolution start = truth.nav();
      start.eta[kX] += static_cast<real_t>(offset);
      start.eta[kY] -= static_cast<real_t>(offset);
      start.eta[kZ] += static_cast<real_t>(offset);
      obs.reset(start);
      Vec5 tau = test_force(truth.nav());
      for (int k = 1; k <= 15000; ++k) {
        truth.advance(kNavPeriod, tau, 10);
        obs.update(truth.nav(), tau);
        tau = test_force(truth.nav());
        const double e = static_cast<double>((obs.d_hat() - truth.d()).norm());
        peak[o] = std::max(peak[o], e);
        if (!(e <= 0.01)) t_band[o] = truth.t();
      }
    }
    INFO("offset " << offset << " m: t_band fftes " << t_band[0] << " s (peak " << peak[0]
                   << "), ftes_third_order " << t_band[1] << " s (peak " << peak[1]
                   << "), ftes_homogeneous " << t_band[2] << " s (peak " << peak[2] << ")");
    REQUIRE(t_band[0] < 300);
    REQUIRE(t_band[0] < t_band[1]);
    REQUIRE(t_band[0] < t_band[2]);
  }
}
