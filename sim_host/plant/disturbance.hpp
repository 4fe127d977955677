// External disturbance tau_c acting on the true vehicle (host truth only).
// Paper (26): tau_c,k = bias_k sign(nu_k) + amplitude_k sin(rate_k t)   (N, N m).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace auv::sim {

using Vec5d = Eigen::Matrix<double, 5, 1>;

struct DisturbanceSpec {
  Vec5d bias = Vec5d::Zero();
  Vec5d amplitude = Vec5d::Zero();
  Vec5d angular_rate = Vec5d::Zero();  // rad/s

  // The values of (26).
  static DisturbanceSpec paper() {
    DisturbanceSpec d;
    d.bias << 0.2, 0.1, 0.05, 0.2, 0.3;
    d.amplitude << 0.3, 0.2, 0.1, 0.1, 0.2;
    d.angular_rate << 1.0 / 10, 1.0 / 20, 1.0 / 5, 1.0 / 10, 1.0 / 10;
    return d;
  }

  Vec5d force(double t, const Vec5d& nu) const {
    Vec5d f;
    for (int k = 0; k < 5; ++k) {
      const double sgn = nu[k] > 0 ? 1.0 : (nu[k] < 0 ? -1.0 : 0.0);
      f[k] = bias[k] * sgn + amplitude[k] * std::sin(angular_rate[k] * t);
    }
    return f;
  }
};

}  // namespace auv::sim
