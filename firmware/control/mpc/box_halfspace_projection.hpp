// Exact Euclidean projection onto {lo <= u <= hi} intersected with {a^T u <= b}.
//
// KKT of min 1/2 |u - z|^2 over that set: u = clip(z - lambda a) with lambda >= 0 and
// lambda (a^T u - b) = 0. phi(lambda) = a^T clip(z - lambda a) is continuous, piecewise linear
// and non-increasing, with at most 2n breakpoints (where a component hits a bound). The root is
// found by sorting the breakpoints and solving the one linear piece that crosses b: a bounded,
// exact, heap-free procedure (no iteration on a tolerance).
//
// If even min over the box of a^T u exceeds b (box and halfspace do not intersect), the result
// is the limit lambda -> infinity: every component with a_i != 0 at the bound that minimises
// a^T u, the others clipped z_i; `feasible` is false.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "firmware/core/config.hpp"

namespace auv {

template <int n>
struct BoxHalfspaceProjection {
  Eigen::Matrix<real_t, n, 1> u;
  real_t lambda;  // the multiplier above (0 if clip(z) already satisfies the halfspace)
  bool feasible;  // box and halfspace intersect
};

template <int n>
Eigen::Matrix<real_t, n, 1> clip_box(const Eigen::Matrix<real_t, n, 1>& z,
                                     const Eigen::Matrix<real_t, n, 1>& lo,
                                     const Eigen::Matrix<real_t, n, 1>& hi) {
  Eigen::Matrix<real_t, n, 1> u;
  for (int i = 0; i < n; ++i) u[i] = z[i] < lo[i] ? lo[i] : (z[i] > hi[i] ? hi[i] : z[i]);
  return u;
}

// min over the box of a^T u (the best any box point can do for the halfspace).
template <int n>
real_t box_min_dot(const Eigen::Matrix<real_t, n, 1>& a, const Eigen::Matrix<real_t, n, 1>& lo,
                   const Eigen::Matrix<real_t, n, 1>& hi) {
  real_t s = 0;
  for (int i = 0; i < n; ++i) s += a[i] > R(0) ? a[i] * lo[i] : a[i] * hi[i];
  return s;
}

template <int n>
BoxHalfspaceProjection<n> project_box_halfspace(const Eigen::Matrix<real_t, n, 1>& z,
                                                const Eigen::Matrix<real_t, n, 1>& lo,
                                                const Eigen::Matrix<real_t, n, 1>& hi,
                                                const Eigen::Matrix<real_t, n, 1>& a, real_t b) {
  using V = Eigen::Matrix<real_t, n, 1>;
  BoxHalfspaceProjection<n> out;
  out.u = clip_box<n>(z, lo, hi);
  out.lambda = 0;
  out.feasible = true;
  if (a.dot(out.u) <= b) return out;

  // Positive breakpoints, sorted ascending (insertion sort over at most 2n values).
  real_t bp[2 * n];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (a[i] == R(0)) continue;
    const real_t t1 = (z[i] - hi[i]) / a[i];
    const real_t t2 = (z[i] - lo[i]) / a[i];
    if (t1 > R(0)) bp[m++] = t1;
    if (t2 > R(0)) bp[m++] = t2;
  }
  for (int i = 1; i < m; ++i) {
    const real_t v = bp[i];
    int j = i - 1;
    while (j >= 0 && bp[j] > v) {
      bp[j + 1] = bp[j];
      --j;
    }
    bp[j + 1] = v;
  }

  real_t prev = 0;
  for (int s = 0; s < m; ++s) {
    const real_t t = bp[s];
    const V ut = clip_box<n>(V(z - t * a), lo, hi);
    if (a.dot(ut) > b) {
      prev = t;
      continue;
    }
    // The root lies in (prev, t]: on this piece the free set is fixed; classify at the middle.
    const real_t mid = R(0.5) * (prev + t);
    real_t fixed_part = 0, free_z = 0, free_aa = 0;
    for (int i = 0; i < n; ++i) {
      const real_t zi = z[i] - mid * a[i];
      if (zi <= lo[i]) {
        fixed_part += a[i] * lo[i];
      } else if (zi >= hi[i]) {
        fixed_part += a[i] * hi[i];
      } else {
        free_z += a[i] * z[i];
        free_aa += a[i] * a[i];
      }
    }
    real_t lam = free_aa > R(0) ? (fixed_part + free_z - b) / free_aa : t;
    if (!(lam > prev)) lam = prev;
    if (!(lam < t)) lam = t;
    V u = clip_box<n>(V(z - lam * a), lo, hi);
    // Rounding may leave a^T u a few ulps above b: step lambda up by the residual (at least a
    // few ulps), never past t, where phi(t) <= b holds. An excess at the rounding floor of the
    // dot product itself (16 ulp of sum |a_i u_i| + |b|) cannot be stepped away and is accepted:
    // jumping to t instead would move u to the next breakpoint, arbitrarily far.
    const real_t ulp = std::numeric_limits<real_t>::epsilon();
    const auto above = [&](const V& v) {
      const real_t floor = R(16) * ulp * (a.cwiseAbs().dot(v.cwiseAbs()) + std::fabs(b));
      return a.dot(v) > b + floor;
    };
    for (int k = 0; k < 8 && a.dot(u) > b && free_aa > R(0); ++k) {
      const real_t excess = a.dot(u) - b;
      real_t step = excess / free_aa;
      const real_t min_step = R(4) * ulp * (std::fabs(lam) + R(1)) * static_cast<real_t>(1 << k);
      if (step < min_step) step = min_step;
      lam = lam + step < t ? lam + step : t;
      u = clip_box<n>(V(z - lam * a), lo, hi);
    }
    if (above(u)) {
      lam = t;
      u = ut;
    }
    out.u = u;
    out.lambda = lam;
    return out;
  }
  // phi stays above b for every lambda: the sets do not intersect.
  out.feasible = false;
  out.lambda = m > 0 ? bp[m - 1] : R(0);
  for (int i = 0; i < n; ++i) {
    if (a[i] > R(0)) out.u[i] = lo[i];
    if (a[i] < R(0)) out.u[i] = hi[i];
  }
  return out;
}

}  // namespace auv
