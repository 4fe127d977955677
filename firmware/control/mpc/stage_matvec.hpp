// Matrix-vector products of the 5 x 5 stage blocks (Riccati sweep, QP gradient, rollouts of the
// linearised states): y += a x and y += a' x. In a float build, straight loops (small_product:
// one pass over a, the vector in registers); on the Cortex-M7 Eigen's lazy product evaluates
// each coefficient as a separate reduction. The call sites (masked_riccati.hpp, box_qp.hpp) use
// these in a float build only and keep their Eigen expressions in double, so the double results
// stay bit for bit what they were (the summation order differs between the two).
#pragma once

#include <Eigen/Core>

#include "firmware/control/mpc/small_products.hpp"
#include "firmware/core/config.hpp"

namespace auv {

inline constexpr bool kLoopMatVec = sizeof(real_t) < sizeof(double);

// *y += a x.
template <int r, int k>
void add_mat_vec(const Eigen::Matrix<real_t, r, k>& a, const Eigen::Matrix<real_t, k, 1>& x,
                 Eigen::Matrix<real_t, r, 1>* y) {
  if constexpr (kLoopMatVec) {
    small_product<false, true, r, k, 1>(a, x, y);
  } else {
    y->noalias() += a * x;
  }
}

// *y += a' x.
template <int r, int k>
void add_mat_t_vec(const Eigen::Matrix<real_t, k, r>& a, const Eigen::Matrix<real_t, k, 1>& x,
                   Eigen::Matrix<real_t, r, 1>* y) {
  if constexpr (kLoopMatVec) {
    small_product<true, true, r, k, 1>(a, x, y);
  } else {
    y->noalias() += a.transpose() * x;
  }
}

// *y = a x.
template <int r, int k>
void set_mat_vec(const Eigen::Matrix<real_t, r, k>& a, const Eigen::Matrix<real_t, k, 1>& x,
                 Eigen::Matrix<real_t, r, 1>* y) {
  if constexpr (kLoopMatVec) {
    small_product<false, false, r, k, 1>(a, x, y);
  } else {
    y->noalias() = a * x;
  }
}

}  // namespace auv
