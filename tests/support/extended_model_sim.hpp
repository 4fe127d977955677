// A truth simulation of the extended model (7) for observer tests: the nominal vehicle (the
// observer's own model, so (7) holds exactly) driven by a known body force tau and a known
// smooth body-frame disturbance tau_d(t) = bias + amplitude * sin(rate t + phase). The truth is
// integrated with RK4 at a fine step and sampled at the navigation rate.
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

  Vec5 at(double t) const {
    Vec5 out;
    for (int k = 0; k < 5; ++k) {
      out[k] =
          bias[k] + amplitude[k] * static_cast<real_t>(std::sin(static_cast<double>(rate) * t +
                                                                static_cast<double>(phase[k])));
    }
    return out;
  }
};

class ExtendedModelTruth {
 public:
  ExtendedModelTruth(const Model& m, const SmoothDisturbance& dist, const Vec5& eta0,
                     const Vec5& nu0)
      : m_(m), dist_(dist), eta_(eta0), nu_(nu0) {}

  // Advances by dt with tau held, in n RK4 sub-steps.
  void advance(double dt, const Vec5& tau, int n = 20) {
    const double hs = dt / n;
    for (int i = 0; i < n; ++i) {
      rk4(t_, hs, tau);
      t_ += hs;
    }
  }

  NavSolution nav() const {
    NavSolution s;
    s.stamp = micros(t_);
    s.eta = eta_;
    s.nu = nu_;
    return s;
  }
  // The true extended state z3 = d = J M*^-1 tau_d at the current time.
  Vec5 d() const { return earth_acceleration(m_, eta_, dist_.at(t_)); }
  Vec5 tau_d() const { return dist_.at(t_); }
  double t() const { return t_; }
  const Vec5& eta() const { return eta_; }
  const Vec5& nu() const { return nu_; }

 private:
  void deriv(double t, const Vec5& eta, const Vec5& nu, const Vec5& tau, Vec5* deta,
             Vec5* dnu) const {
    *deta = kinematics_J(eta) * nu;
    *dnu = m_.nu_dot(eta, nu, tau + dist_.at(t));
  }
  void rk4(double t, double h, const Vec5& tau) {
    const real_t hr = static_cast<real_t>(h);
    Vec5 e1, n1, e2, n2, e3, n3, e4, n4;
    deriv(t, eta_, nu_, tau, &e1, &n1);
    deriv(t + h / 2, eta_ + hr / 2 * e1, nu_ + hr / 2 * n1, tau, &e2, &n2);
    deriv(t + h / 2, eta_ + hr / 2 * e2, nu_ + hr / 2 * n2, tau, &e3, &n3);
    deriv(t + h, eta_ + hr * e3, nu_ + hr * n3, tau, &e4, &n4);
    eta_ += hr / 6 * (e1 + 2 * e2 + 2 * e3 + e4);
    nu_ += hr / 6 * (n1 + 2 * n2 + 2 * n3 + n4);
  }

  Model m_;
  SmoothDisturbance dist_;
  Vec5 eta_, nu_;
  double t_ = 0;
};

}  // namespace auv::test
