// Stage-wise access to the bounds of an OcpData (the first input and the first state have boxes
// of their own), the finiteness tests every part of the solver uses, and the check of the data
// a solve starts with. A state bound of +-inf
// means "unbounded": bounded_above / bounded_below are the one place that says so.
#pragma once

#include <cmath>
#include <limits>

#include "firmware/control/mpc/ocp_types.hpp"

namespace auv {

// Input box of stage k (the first input has its own).
template <class D>
const typename D::U& input_lo(const OcpData<D>& d, int k) {
  return k == 0 ? d.u0_lo : d.u_lo;
}
template <class D>
const typename D::U& input_hi(const OcpData<D>& d, int k) {
  return k == 0 ? d.u0_hi : d.u_hi;
}

// State box of x_k (x_1 has its own).
template <class D>
const typename D::X& state_lo(const OcpData<D>& d, int k) {
  return k == 1 ? d.x1_lo : d.x_lo;
}
template <class D>
const typename D::X& state_hi(const OcpData<D>& d, int k) {
  return k == 1 ? d.x1_hi : d.x_hi;
}

// Whether a state-box component constrains at all (+inf upper / -inf lower bound: it does not).
inline bool bounded_above(real_t hi) {
  return hi < std::numeric_limits<real_t>::infinity();
}
inline bool bounded_below(real_t lo) {
  return lo > -std::numeric_limits<real_t>::infinity();
}

template <int n>
bool all_finite_vec(const Eigen::Matrix<real_t, n, 1>& v) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

inline real_t clamp_scalar(real_t x, real_t lo, real_t hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

// Every datum finite (the state bounds may be +-inf, not NaN), the boxes ordered (the first
// input's inside the others), the input weights positive: what the solver requires of its data.
template <class D>
bool ocp_data_valid(const OcpData<D>& d) {
  constexpr int NX = D::NX;
  constexpr int NU = D::NU;
  constexpr int N = D::N;
  if (!all_finite_vec<NX>(d.x0) || !all_finite_vec<NU>(d.r) || !all_finite_vec<NU>(d.u_lo) ||
      !all_finite_vec<NU>(d.u_hi) || !all_finite_vec<NU>(d.u0_lo) || !all_finite_vec<NU>(d.u0_hi) ||
      !all_finite_vec<NU>(d.a) || !std::isfinite(d.b)) {
    return false;
  }
  for (int k = 0; k < N; ++k) {
    if (!all_finite_vec<NU>(d.u_ref[k])) return false;
  }
  for (int i = 0; i < NX; ++i) {
    if (std::isnan(d.x_lo[i]) || std::isnan(d.x_hi[i])) return false;
    if (std::isnan(d.x1_lo[i]) || std::isnan(d.x1_hi[i])) return false;
  }
  for (int i = 0; i < NU; ++i) {
    if (!(d.u_lo[i] <= d.u_hi[i]) || !(d.r[i] > R(0))) return false;
    if (!(d.u_lo[i] <= d.u0_lo[i] && d.u0_lo[i] <= d.u0_hi[i] && d.u0_hi[i] <= d.u_hi[i])) {
      return false;
    }
  }
  return true;
}

}  // namespace auv
