// A truth simulation of the extended model (7) for observer tests: the nominal vehicle (the
// observer's own model, so (7) holds exactly) driven by a known body force tau and a known
// smooth body-frame disturbance tau_d(t) = bias + amplitude * sin(rate t + phase). The truth is
// integrated in double (whatever real_t is) with RK4 at a fine step and sampled at the
// navigation rate, so the float build's observer sees a clean (only float-rounded) measurement.
#pragma once

#include <cmath>

#include "firmware/model/auv_model.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/observer/extended_model.hpp"

namespace auv::test {

struct SmoothDisturbance {
  Vec5 bias = Vec5::Zero();
  Vec5 amplitude = Vec5::Zero();
  Vec5 phase = Vec5::Zero();
  real_t rate = R(0.1);  // rad/s, shared by all components

  Eigen::Matrix<double, 5, 1> at(double t) const {
    Eigen::Matrix<double, 5, 1> out;
    for (int k = 0; k < 5; ++k) {
      out[k] = static_cast<double>(bias[k]) +
               static_cast<double>(amplitude[k]) *
                   std::sin(static_cast<double>(rate) * t + static_cast<double>(phase[k]));
    }
    return out;
  }
};

class ExtendedModelTruth {
 public:
  using V5 = Eigen::Matrix<double, 5, 1>;

  ExtendedModelTruth(const Model& m, const SmoothDisturbance& dist, const Vec5& eta0,
                     const Vec5& nu0)
      : m_(make_model<double>(m.mass.cast<double>(), m.d_lin.cast<double>(),
                              m.d_quad.cast<double>(), static_cast<double>(m.restoring))),
        dist_(dist),
        eta_(eta0.cast<double>()),
        nu_(nu0.cast<double>()) {}

  // Advances by dt with tau held, in n RK4 sub-steps.
  void advance(double dt, const Vec5& tau, int n = 20) {
    const double hs = dt / n;
    const V5 f = tau.cast<double>();
    for (int i = 0; i < n; ++i) {
      rk4(t_, hs, f);
      t_ += hs;
    }
  }

  NavSolution nav() const {
    NavSolution s;
    s.stamp = micros(t_);
    s.eta = eta_.cast<real_t>();
    s.nu = nu_.cast<real_t>();
    return s;
  }
  // The true extended state z3 = d = J M*^-1 tau_d at the current time.
  Vec5 d() const {
    return (kinematics_J(eta_) * dist_.at(t_).cwiseQuotient(m_.mass)).cast<real_t>();
  }
  double t() const { return t_; }
  Vec5 eta() const { return eta_.cast<real_t>(); }
  Vec5 nu() const { return nu_.cast<real_t>(); }

 private:
  void deriv(double t, const V5& eta, const V5& nu, const V5& tau, V5* deta, V5* dnu) const {
    *deta = kinematics_J(eta) * nu;
    *dnu = m_.nu_dot(eta, nu, tau + dist_.at(t));
  }
  void rk4(double t, double h, const V5& tau) {
    V5 e1, n1, e2, n2, e3, n3, e4, n4;
    deriv(t, eta_, nu_, tau, &e1, &n1);
    deriv(t + h / 2, eta_ + h / 2 * e1, nu_ + h / 2 * n1, tau, &e2, &n2);
    deriv(t + h / 2, eta_ + h / 2 * e2, nu_ + h / 2 * n2, tau, &e3, &n3);
    deriv(t + h, eta_ + h * e3, nu_ + h * n3, tau, &e4, &n4);
    eta_ += h / 6 * (e1 + 2 * e2 + 2 * e3 + e4);
    nu_ += h / 6 * (n1 + 2 * n2 + 2 * n3 + n4);
  }

  ModelT<double> m_;
  SmoothDisturbance dist_;
  V5 eta_, nu_;
  double t_ = 0;
};

}  // namespace auv::test
