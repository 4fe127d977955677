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

// The Jacobian of a later stage, *out = base + h fx m (base: fx or fu, m: the previous
// stage's Jacobian), using only the columns of fx listed in Cols (all if empty); column form
// on x86 hosts, dot products otherwise (small_products.hpp, kColumnProducts).
template <int... Cols, class MX, class M>
void stage_jacobian(const MX& fx, const M& base, const M& m, real_t h, M* out) {
  constexpr int n = MX::RowsAtCompileTime;
  for (int j = 0; j < M::ColsAtCompileTime; ++j) {
    if constexpr (kColumnProducts) {
      Eigen::Matrix<real_t, n, 1> s = Eigen::Matrix<real_t, n, 1>::Zero();
      if constexpr (sizeof...(Cols) == 0) {
        for (int l = 0; l < n; ++l) add_scaled_column<n>(fx, l, m(l, j), &s);
      } else {
        (add_scaled_column<n>(fx, Cols, m(Cols, j), &s), ...);
      }
      out->col(j) = base.col(j) + h * s;
    } else {
      real_t mj[n];
      for (int l = 0; l < n; ++l) mj[l] = m(l, j);
      for (int i = 0; i < n; ++i) {
        real_t s = 0;
        if constexpr (sizeof...(Cols) == 0) {
          for (int l = 0; l < n; ++l) s += fx(i, l) * mj[l];
        } else {
          ((s += fx(i, Cols) * mj[Cols]), ...);
        }
        (*out)(i, j) = base(i, j) + h * s;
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
  const real_t h2 = R(0.5) * h;

  if (!f(x, u, &k1, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    a1 = fx;
    b1 = fu;
  }
  X xs = x + h2 * k1;
  if (!f(xs, u, &k2, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    stage_jacobian<FxCols...>(fx, fx, a1, h2, &a2);
    stage_jacobian<FxCols...>(fx, fu, b1, h2, &b2);
  }
  xs = x + h2 * k2;
  if (!f(xs, u, &k3, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    stage_jacobian<FxCols...>(fx, fx, a2, h2, &a3);
    stage_jacobian<FxCols...>(fx, fu, b2, h2, &b3);
  }
  xs = x + h * k3;
  if (!f(xs, u, &k4, jac ? &fx : nullptr, jac ? &fu : nullptr)) return false;
  if (jac) {
    stage_jacobian<FxCols...>(fx, fx, a3, h, &a4);
    stage_jacobian<FxCols...>(fx, fu, b3, h, &b4);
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
