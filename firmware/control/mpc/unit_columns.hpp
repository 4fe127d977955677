// Products with a state Jacobian A some of whose columns are exact unit columns (A e_j = e_j),
// for the Riccati sweep and the QP gradient (masked_riccati.hpp, box_qp.hpp). The position
// layer's A is the identity except in the columns of theta and psi (the kinematics depend on
// the angles only, and rk4.hpp keeps the other columns exact), so M A, A' M, A x and A' x
// need 2 dense columns instead of 5. The mask is read off A itself by exact comparison, so
// a problem gets whatever saving its Jacobian allows and a dense A (mask 0) takes the dense
// path; for a unit column the product is a copy, which equals the dense sum exactly (the
// other terms are multiples of exact zeros).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "firmware/control/mpc/small_products.hpp"
#include "firmware/core/config.hpp"

namespace auv {

// Bit j set: column j of a is the j-th unit vector, exactly.
template <int n>
std::uint16_t unit_columns(const Eigen::Matrix<real_t, n, n>& a) {
  static_assert(n <= 16, "the mask has 16 bits");
  std::uint16_t mask = 0;
  for (int j = 0; j < n; ++j) {
    bool unit = true;
    for (int i = 0; i < n; ++i) unit = unit && a(i, j) == (i == j ? R(1) : R(0));
    if (unit) mask = static_cast<std::uint16_t>(mask | (1u << j));
  }
  return mask;
}

inline bool is_unit(std::uint16_t mask, int j) {
  return ((mask >> j) & 1u) != 0;
}

// *out = m a.
template <int r, int n>
void times_a(const Eigen::Matrix<real_t, r, n>& m, const Eigen::Matrix<real_t, n, n>& a,
             std::uint16_t unit, Eigen::Matrix<real_t, r, n>* out) {
  for (int j = 0; j < n; ++j) {
    if (is_unit(unit, j)) {
      out->col(j) = m.col(j);
      continue;
    }
    if constexpr (kColumnProducts) {
      Eigen::Matrix<real_t, r, 1> s = Eigen::Matrix<real_t, r, 1>::Zero();
      for (int l = 0; l < n; ++l) add_scaled_column<r>(m, l, a(l, j), &s);
      out->col(j) = s;
    } else {
      real_t aj[n];
      for (int l = 0; l < n; ++l) aj[l] = a(l, j);
      for (int i = 0; i < r; ++i) {
        real_t s = 0;
        for (int l = 0; l < n; ++l) s += m(i, l) * aj[l];
        (*out)(i, j) = s;
      }
    }
  }
}

// *out += a' m.
template <int n, int c>
void add_at_times(const Eigen::Matrix<real_t, n, n>& a, std::uint16_t unit,
                  const Eigen::Matrix<real_t, n, c>& m, Eigen::Matrix<real_t, n, c>* out) {
  for (int j = 0; j < n; ++j) {
    if (is_unit(unit, j)) {
      out->row(j) += m.row(j);
      continue;
    }
    real_t aj[n];
    for (int l = 0; l < n; ++l) aj[l] = a(l, j);
    for (int i = 0; i < c; ++i) {
      real_t s = (*out)(j, i);
      for (int l = 0; l < n; ++l) s += aj[l] * m(l, i);
      (*out)(j, i) = s;
    }
  }
}

// a x.
template <int n>
Eigen::Matrix<real_t, n, 1> a_times(const Eigen::Matrix<real_t, n, n>& a, std::uint16_t unit,
                                    const Eigen::Matrix<real_t, n, 1>& x) {
  Eigen::Matrix<real_t, n, 1> y;
  for (int i = 0; i < n; ++i) {
    real_t s = is_unit(unit, i) ? x[i] : R(0);
    for (int j = 0; j < n; ++j) {
      if (!is_unit(unit, j)) s += a(i, j) * x[j];
    }
    y[i] = s;
  }
  return y;
}

}  // namespace auv
