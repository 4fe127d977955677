// One classical Runge-Kutta step x_{k+1} = F(x_k, u_k) with the input held over the step
// (zero-order hold), and its exact Jacobians A = dF/dx, B = dF/du by the chain rule through
// the four stages (no finite differences).
//
// f(x, u, &xdot, fx, fu) evaluates the vector field and, when fx / fu are non-null, its
// Jacobians. Returns false if the field is undefined there (e.g. |theta| >= pi/2).
//
// FxCols...: if given, the only columns of fx that can be non-zero (the kinematics depend on
// theta and psi only); the chain-rule products fx * M then use just those rows of M (a rank-2
// update instead of a 5x5 product for the position layer). Empty: fx dense.
#pragma once

#include <Eigen/Core>

#include "firmware/control/mpc/small_products.hpp"
#include "firmware/core/config.hpp"

namespace auv {

// fx * m, using only the columns of fx listed in Cols (all if empty).
template <int... Cols, class MX, class M>
void fx_times(const MX& fx, const M& m, M* out) {
  if constexpr (sizeof...(Cols) == 0) {
    mul(fx, m, out);
  } else {
    for (int j = 0; j < M::ColsAtCompileTime; ++j) {
      for (int i = 0; i < M::RowsAtCompileTime; ++i) {
        real_t s = 0;
        ((s += fx(i, Cols) * m(Cols, j)), ...);
        (*out)(i, j) = s;
      }
    }
  }
}

template <int NX, int NU, class F, int... FxCols>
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
  MXX ta;
  MXU tb;
  const real_t h2 = R(0.5) * h;

  if (!f(x, u, &k1, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a1 = fx;
    b1 = fu;
  }
  X xs = x + h2 * k1;
  if (!f(xs, u, &k2, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    fx_times<FxCols...>(fx, a1, &ta);
    fx_times<FxCols...>(fx, b1, &tb);
    a2 = fx + h2 * ta;
    b2 = fu + h2 * tb;
  }
  xs = x + h2 * k2;
  if (!f(xs, u, &k3, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    fx_times<FxCols...>(fx, a2, &ta);
    fx_times<FxCols...>(fx, b2, &tb);
    a3 = fx + h2 * ta;
    b3 = fu + h2 * tb;
  }
  xs = x + h * k3;
  if (!f(xs, u, &k4, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    fx_times<FxCols...>(fx, a3, &ta);
    fx_times<FxCols...>(fx, b3, &tb);
    a4 = fx + h * ta;
    b4 = fu + h * tb;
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
