// Matrix products of the small fixed-size blocks of the Riccati stages and the RK4 Jacobians
// (5 x 5 for both MPC layers). Straight loops with compile-time bounds that keep one column of
// the right factor in registers: on the Cortex-M7 Eigen's lazy product reloads both factors
// for every coefficient and, for `+=`, calls a coefficient function per entry (measured with
// tests/target/step_report.py --profile: the largest single item of the capped step).
#pragma once

#include <Eigen/Core>

#include "firmware/core/config.hpp"

namespace auv {

// *out = a b (kAdd: *out += a b), or with kTransA a' b.
template <bool kTransA, bool kAdd, int r, int k, int c, class MA>
void small_product(const MA& a, const Eigen::Matrix<real_t, k, c>& b,
                   Eigen::Matrix<real_t, r, c>* out) {
  for (int j = 0; j < c; ++j) {
    real_t bj[k];
    for (int l = 0; l < k; ++l) bj[l] = b(l, j);
    for (int i = 0; i < r; ++i) {
      real_t s = kAdd ? (*out)(i, j) : R(0);
      for (int l = 0; l < k; ++l) s += (kTransA ? a(l, i) : a(i, l)) * bj[l];
      (*out)(i, j) = s;
    }
  }
}

// *out = a b.
template <int r, int k, int c>
void mul(const Eigen::Matrix<real_t, r, k>& a, const Eigen::Matrix<real_t, k, c>& b,
         Eigen::Matrix<real_t, r, c>* out) {
  small_product<false, false, r, k, c>(a, b, out);
}

// *out += a b.
template <int r, int k, int c>
void mul_add(const Eigen::Matrix<real_t, r, k>& a, const Eigen::Matrix<real_t, k, c>& b,
             Eigen::Matrix<real_t, r, c>* out) {
  small_product<false, true, r, k, c>(a, b, out);
}

// *out = a' b.
template <int r, int k, int c>
void tmul(const Eigen::Matrix<real_t, k, r>& a, const Eigen::Matrix<real_t, k, c>& b,
          Eigen::Matrix<real_t, r, c>* out) {
  small_product<true, false, r, k, c>(a, b, out);
}

}  // namespace auv
