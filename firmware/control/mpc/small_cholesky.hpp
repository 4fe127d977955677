// Cholesky factorisation and solve for the small fixed-size SPD matrices of the Riccati stages
// (the input Hessian, NU x NU = 5 x 5). Straight loops with compile-time bounds: at this size
// Eigen's LLT spends most of its time in block and size logic (measured: factorisation and the
// solves were ~16 % of the instructions of the worst instance, docs/solver.md).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "firmware/core/config.hpp"

namespace auv {

// a = L L^T in place: the lower triangle of *a becomes L (the strict upper triangle is left
// as it was and never read), *inv_diag the reciprocals of L's diagonal (the solves multiply).
// Returns false if a pivot is not positive (or not finite): the matrix is not numerically
// positive definite.
template <int n>
bool cholesky_in_place(Eigen::Matrix<real_t, n, n>* a, Eigen::Matrix<real_t, n, 1>* inv_diag) {
  Eigen::Matrix<real_t, n, n>& m = *a;
  for (int j = 0; j < n; ++j) {
    real_t d = m(j, j);
    for (int k = 0; k < j; ++k) d -= m(j, k) * m(j, k);
    if (!(d > R(0)) || !std::isfinite(d)) return false;
    const real_t l = std::sqrt(d);
    m(j, j) = l;
    const real_t inv = R(1) / l;
    (*inv_diag)[j] = inv;
    for (int i = j + 1; i < n; ++i) {
      real_t s = m(i, j);
      for (int k = 0; k < j; ++k) s -= m(i, k) * m(j, k);
      m(i, j) = s * inv;
    }
  }
  return true;
}

// Solves L L^T X = B in place for the first `cols` (<= m) columns of *b (L and inv_diag from
// cholesky_in_place).
template <int n, int m, int cols = m>
void cholesky_solve(const Eigen::Matrix<real_t, n, n>& l,
                    const Eigen::Matrix<real_t, n, 1>& inv_diag, Eigen::Matrix<real_t, n, m>* b) {
  static_assert(cols <= m, "more columns than the matrix has");
  Eigen::Matrix<real_t, n, m>& x = *b;
  for (int c = 0; c < cols; ++c) {
    for (int i = 0; i < n; ++i) {  // L y = b
      real_t s = x(i, c);
      for (int k = 0; k < i; ++k) s -= l(i, k) * x(k, c);
      x(i, c) = s * inv_diag[i];
    }
    for (int i = n - 1; i >= 0; --i) {  // L^T x = y
      real_t s = x(i, c);
      for (int k = i + 1; k < n; ++k) s -= l(k, i) * x(k, c);
      x(i, c) = s * inv_diag[i];
    }
  }
}

}  // namespace auv
