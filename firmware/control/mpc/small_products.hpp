// Matrix products of the small fixed-size blocks of the Riccati stages (5 x 5 for both MPC
// layers). Straight loops with compile-time bounds that keep one column of the right factor in
// registers: on the Cortex-M7 Eigen's lazy product reloads both factors for every coefficient and,
// for `+=`, calls a coefficient function per entry (measured with tests/target/step_report.py
// --profile: the largest single item of the capped step).
#pragma once

#include <Eigen/Core>

#include "firmware/core/config.hpp"

namespace auv {

// Whether the products below run in column form: *s += x a.col(l) for one term l at a time,
// each output entry still summed in the order l = 0, 1, ... (so the rounding is that of the
// dot-product loop), but r entries updated by one contiguous vector operation, which Eigen
// packs into SSE2 lanes (mul, then add per lane: no reassociation, no -ffast-math; x86-64 has
// no FMA contraction at its baseline ISA, so the results are those of the loops bit for bit).
// Elsewhere the dot-product loops stay: on the Cortex-M7 (no SIMD) their right-hand column
// stays in registers (the column form measured +1.6 % median on the paper replay there), and
// on aarch64 GCC contracts multiply-adds, so the same bits would first have to be shown.
#ifdef EIGEN_VECTORIZE_SSE2
inline constexpr bool kColumnProducts = true;
#else
inline constexpr bool kColumnProducts = false;
#endif

// *s += x a.col(l).
template <int r, class MA>
inline void add_scaled_column(const MA& a, int l, real_t x, Eigen::Matrix<real_t, r, 1>* s) {
  s->noalias() += a.col(l) * x;
}

// *out = a b (kAdd: *out += a b), or with kTransA a' b (always dot products: a row of a' is
// strided, no contiguous column to scale).
template <bool kTransA, bool kAdd, int r, int k, int c, class MA>
void small_product(const MA& a, const Eigen::Matrix<real_t, k, c>& b,
                   Eigen::Matrix<real_t, r, c>* out) {
  for (int j = 0; j < c; ++j) {
    if constexpr (kColumnProducts && !kTransA) {
      Eigen::Matrix<real_t, r, 1> s;
      if constexpr (kAdd) {
        s = out->col(j);
      } else {
        s.setZero();
      }
      for (int l = 0; l < k; ++l) add_scaled_column<r>(a, l, b(l, j), &s);
      out->col(j) = s;
    } else {
      real_t bj[k];
      for (int l = 0; l < k; ++l) bj[l] = b(l, j);
      for (int i = 0; i < r; ++i) {
        real_t s = kAdd ? (*out)(i, j) : R(0);
        for (int l = 0; l < k; ++l) s += (kTransA ? a(l, i) : a(i, l)) * bj[l];
        (*out)(i, j) = s;
      }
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
