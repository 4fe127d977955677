// One classical Runge-Kutta step x_{k+1} = F(x_k, u_k) with the input held over the step
// (zero-order hold), and its exact Jacobians A = dF/dx, B = dF/du by the chain rule through
// the four stages (no finite differences).
//
// f(x, u, &xdot, fx, fu) evaluates the vector field and, when fx / fu are non-null, its
// Jacobians. Returns false if the field is undefined there (e.g. |theta| >= pi/2).
#pragma once

#include <Eigen/Core>

#include "firmware/core/config.hpp"

namespace auv {

template <int NX, int NU, class F>
bool rk4_step(const F& f, const Eigen::Matrix<real_t, NX, 1>& x,
              const Eigen::Matrix<real_t, NU, 1>& u, real_t h, Eigen::Matrix<real_t, NX, 1>* xn,
              Eigen::Matrix<real_t, NX, NX>* A, Eigen::Matrix<real_t, NX, NU>* B) {
  using X = Eigen::Matrix<real_t, NX, 1>;
  using MXX = Eigen::Matrix<real_t, NX, NX>;
  using MXU = Eigen::Matrix<real_t, NX, NU>;
  const bool jac = A != nullptr && B != nullptr;
  X k1, k2, k3, k4;
  MXX fx;
  MXU fu;
  MXX a1, a2, a3, a4;  // dk_i/dx
  MXU b1, b2, b3, b4;  // dk_i/du
  const real_t h2 = R(0.5) * h;

  if (!f(x, u, &k1, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a1 = fx;
    b1 = fu;
  }
  X xs = x + h2 * k1;
  if (!f(xs, u, &k2, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a2 = fx;
    a2.noalias() += h2 * (fx * a1);
    b2 = fu;
    b2.noalias() += h2 * (fx * b1);
  }
  xs = x + h2 * k2;
  if (!f(xs, u, &k3, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a3 = fx;
    a3.noalias() += h2 * (fx * a2);
    b3 = fu;
    b3.noalias() += h2 * (fx * b2);
  }
  xs = x + h * k3;
  if (!f(xs, u, &k4, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a4 = fx;
    a4.noalias() += h * (fx * a3);
    b4 = fu;
    b4.noalias() += h * (fx * b3);
  }
  const real_t h6 = h / R(6);
  *xn = x + h6 * (k1 + R(2) * k2 + R(2) * k3 + k4);
  if (jac) {
    *A = MXX::Identity() + h6 * (a1 + R(2) * a2 + R(2) * a3 + a4);
    *B = h6 * (b1 + R(2) * b2 + R(2) * b3 + b4);
  }
  return true;
}

}  // namespace auv
