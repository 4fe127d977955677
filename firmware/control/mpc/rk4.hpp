// One classical Runge-Kutta step x_{k+1} = F(x_k, u_k) with the input held over the step
// (zero-order hold), and its exact Jacobians A = dF/dx, B = dF/du by the chain rule through
// the four stages (no finite differences).
//
// f(x, u, &xdot, fx, fu) evaluates the vector field and, when fx / fu are non-null, its
// Jacobians. Returns false if the field is undefined there (e.g. |theta| >= pi/2).
//
// Field: the compile-time sparsity of fx and fu (FieldSparsity; dense if not given), a superset
// of the entries the field can set non-zero (the others it sets to zero). The stage Jacobians
// a_i = dk_i/dx, b_i = dk_i/du then have the patterns a_1 = fx, a_{i+1} = fx + fx a_i (likewise
// b with fu), and only those entries are computed, each sum over the non-zero terms only. The
// result equals the dense chain rule (the default pattern) bit for bit, as test_dlmpc checks on
// the host: a skipped term is a finite value times an exact zero, which leaves a sum started at
// +0 unchanged, and an entry outside its pattern is +0 in the dense products too (A, B get
// exact 0 and 1 there; unit_columns.hpp reads the unit columns of A off the values). Where the
// compiler contracts multiply-adds (Cortex-M7) the roundings follow its contraction choices.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>

#include "firmware/core/config.hpp"

namespace auv {

// Sparsity pattern of a matrix with sizeof...(Rows) rows and C columns: bit j of the i-th of
// Rows set if entry (i, j) may be non-zero.
template <int C, std::uint32_t... Rows>
struct Sparsity {
  static_assert(C <= 32, "a row has 32 bits");
  static constexpr int kRows = static_cast<int>(sizeof...(Rows));
  static constexpr int kCols = C;
  static constexpr std::uint32_t row(int i) {
    constexpr std::uint32_t r[] = {Rows...};
    return r[i];
  }
  static constexpr bool nz(int i, int j) { return ((row(i) >> j) & 1u) != 0; }
  static constexpr bool col_nz(int j) {
    bool any = false;
    for (int i = 0; i < kRows; ++i) any = any || nz(i, j);
    return any;
  }
};

// x + a y entry by entry: the stage points of the RK4 step (the same operations, in the same
// order, as the Eigen expression, which the M7 build calls out of line in the rollout loop).
template <int n>
Eigen::Matrix<real_t, n, 1> plus_scaled(const Eigen::Matrix<real_t, n, 1>& x, real_t a,
                                        const Eigen::Matrix<real_t, n, 1>& y) {
  Eigen::Matrix<real_t, n, 1> r;
  for (int i = 0; i < n; ++i) r[i] = x[i] + a * y[i];
  return r;
}

namespace rk4_detail {

template <int C, std::size_t... I>
Sparsity<C, (static_cast<void>(I), (C == 32 ? ~0u : (1u << C) - 1u))...> dense(
    std::index_sequence<I...>);

// Row i of base + fx m.
template <class Fx, class Base, class M>
constexpr std::uint32_t stage_row(int i) {
  std::uint32_t r = Base::row(i);
  for (int l = 0; l < Fx::kCols; ++l) {
    if (Fx::nz(i, l)) r |= M::row(l);
  }
  return r;
}

template <class Fx, class Base, class M, std::size_t... I>
Sparsity<Base::kCols, stage_row<Fx, Base, M>(static_cast<int>(I))...> stage(
    std::index_sequence<I...>);

}  // namespace rk4_detail

template <int R, int C>
using DenseSparsity = decltype(rk4_detail::dense<C>(std::make_index_sequence<R>{}));

// Pattern of base + fx m.
template <class Fx, class Base, class M>
using StageSparsity =
    decltype(rk4_detail::stage<Fx, Base, M>(std::make_index_sequence<Base::kRows>{}));

// The sparsity of a vector field's Jacobians fx (NX x NX) and fu (NX x NU).
template <class FxPattern, class FuPattern>
struct FieldSparsity {
  using Fx = FxPattern;
  using Fu = FuPattern;
};

template <int NX, int NU>
using DenseField = FieldSparsity<DenseSparsity<NX, NX>, DenseSparsity<NX, NU>>;

namespace rk4_detail {

// Entry (i, j) of fx m over the terms non-zero in both patterns, summed in the order of l.
template <class PFx, class PM, int i, int j, class MX, std::size_t... L>
real_t sparse_dot(const MX& fx, const real_t* mj, std::index_sequence<L...>) {
  real_t s = 0;
  ((PFx::nz(i, static_cast<int>(L)) && PM::nz(static_cast<int>(L), j)
        ? static_cast<void>(s += fx(i, static_cast<int>(L)) * mj[L])
        : static_cast<void>(0)),
   ...);
  return s;
}

// Column j of *out = base + h fx m on the pattern of the result.
template <class PFx, class PBase, class PM, int j, class MX, class M, std::size_t... I>
void stage_column(const MX& fx, const M& base, const M& m, real_t h, M* out,
                  std::index_sequence<I...> rows) {
  using POut = StageSparsity<PFx, PBase, PM>;
  constexpr int n = MX::RowsAtCompileTime;
  if constexpr (POut::col_nz(j)) {
    // The column of m in registers (out may alias nothing, but the compiler cannot know).
    real_t mj[n] = {};
    ((PM::nz(static_cast<int>(I), j) ? static_cast<void>(mj[I] = m(static_cast<int>(I), j))
                                     : static_cast<void>(0)),
     ...);
    ((POut::nz(static_cast<int>(I), j)
          ? static_cast<void>((*out)(static_cast<int>(I), j) =
                                  base(static_cast<int>(I), j) +
                                  h * sparse_dot<PFx, PM, static_cast<int>(I), j>(fx, mj, rows))
          : static_cast<void>(0)),
     ...);
  }
}

template <class PFx, class PBase, class PM, class MX, class M, std::size_t... J>
void stage_jacobian(const MX& fx, const M& base, const M& m, real_t h, M* out,
                    std::index_sequence<J...>) {
  constexpr int n = MX::RowsAtCompileTime;
  (stage_column<PFx, PBase, PM, static_cast<int>(J)>(fx, base, m, h, out,
                                                     std::make_index_sequence<n>{}),
   ...);
}

// Entry e (column-major) of *out = id + h6 (k1 + 2 k2 + 2 k3 + k4) on the pattern P4 of k4
// (which contains those of k1..k3), a term outside its own pattern taken as the +0 it is; id
// elsewhere.
template <bool kIdentity, class P2, class P3, class P4, int e, class M>
void combine_entry(const M& k1, const M& k2, const M& k3, const M& k4, real_t h6, M* out) {
  constexpr int i = e % M::RowsAtCompileTime, j = e / M::RowsAtCompileTime;
  constexpr real_t id = kIdentity && i == j ? R(1) : R(0);
  if constexpr (!P4::nz(i, j)) {
    (*out)(i, j) = id;
  } else {
    const real_t t = k1(i, j) + R(2) * (P2::nz(i, j) ? k2(i, j) : R(0)) +
                     R(2) * (P3::nz(i, j) ? k3(i, j) : R(0)) + k4(i, j);
    (*out)(i, j) = kIdentity ? id + h6 * t : h6 * t;
  }
}

template <bool kIdentity, class P2, class P3, class P4, class M, std::size_t... E>
void combine(const M& k1, const M& k2, const M& k3, const M& k4, real_t h6, M* out,
             std::index_sequence<E...>) {
  (combine_entry<kIdentity, P2, P3, P4, static_cast<int>(E)>(k1, k2, k3, k4, h6, out), ...);
}

template <bool kIdentity, class P2, class P3, class P4, class M>
void combine(const M& k1, const M& k2, const M& k3, const M& k4, real_t h6, M* out) {
  combine<kIdentity, P2, P3, P4>(k1, k2, k3, k4, h6, out,
                                 std::make_index_sequence<static_cast<std::size_t>(
                                     M::RowsAtCompileTime * M::ColsAtCompileTime)>{});
}

}  // namespace rk4_detail

// The Jacobian of a later stage, *out = base + h fx m (base: fx or fu, m: the previous
// stage's Jacobian, with patterns PFx, PBase, PM), on the pattern StageSparsity<PFx, PBase, PM>
// only (entries outside it are left as they are), as sparse dot products (the column form of
// small_products.hpp would have to scale whole columns of fx, most of them zero).
template <class PFx, class PBase, class PM, class MX, class M>
void stage_jacobian(const MX& fx, const M& base, const M& m, real_t h, M* out) {
  rk4_detail::stage_jacobian<PFx, PBase, PM>(
      fx, base, m, h, out,
      std::make_index_sequence<static_cast<std::size_t>(M::ColsAtCompileTime)>{});
}

namespace rk4_detail {

// The step, with (kJac) or without the Jacobians (one instance each, so that the compiler sees
// every stage Jacobian written before it is read).
template <bool kJac, int NX, int NU, class Field, class F>
bool rk4_step(const F& f, const Eigen::Matrix<real_t, NX, 1>& x,
              const Eigen::Matrix<real_t, NU, 1>& u, real_t h, Eigen::Matrix<real_t, NX, 1>* xn,
              Eigen::Matrix<real_t, NX, NX>* A, Eigen::Matrix<real_t, NX, NU>* B) {
  using X = Eigen::Matrix<real_t, NX, 1>;
  using MXX = Eigen::Matrix<real_t, NX, NX>;
  using MXU = Eigen::Matrix<real_t, NX, NU>;
  using PFx = typename Field::Fx;
  using PFu = typename Field::Fu;
  static_assert(PFx::kRows == NX && PFx::kCols == NX && PFu::kRows == NX && PFu::kCols == NU,
                "sparsity patterns of the field's Jacobians");
  // Patterns of a_i = dk_i/dx and b_i = dk_i/du.
  using PA2 = StageSparsity<PFx, PFx, PFx>;
  using PA3 = StageSparsity<PFx, PFx, PA2>;
  using PA4 = StageSparsity<PFx, PFx, PA3>;
  using PB2 = StageSparsity<PFx, PFu, PFu>;
  using PB3 = StageSparsity<PFx, PFu, PB2>;
  using PB4 = StageSparsity<PFx, PFu, PB3>;
  X k1, k2, k3, k4;
  MXX fx;
  MXU fu;
  MXX* const px = kJac ? &fx : nullptr;
  MXU* const pu = kJac ? &fu : nullptr;
  MXX a1, a2, a3, a4;  // dk_i/dx
  MXU b1, b2, b3, b4;  // dk_i/du
  const real_t h2 = R(0.5) * h;

  // a_1 = fx, b_1 = fu at x: evaluated in place.
  if (!f(x, u, &k1, kJac ? &a1 : nullptr, kJac ? &b1 : nullptr)) return false;
  X xs = plus_scaled(x, h2, k1);
  if (!f(xs, u, &k2, px, pu)) return false;
  if constexpr (kJac) {
    auv::stage_jacobian<PFx, PFx, PFx>(fx, fx, a1, h2, &a2);
    auv::stage_jacobian<PFx, PFu, PFu>(fx, fu, b1, h2, &b2);
  }
  xs = plus_scaled(x, h2, k2);
  if (!f(xs, u, &k3, px, pu)) return false;
  if constexpr (kJac) {
    auv::stage_jacobian<PFx, PFx, PA2>(fx, fx, a2, h2, &a3);
    auv::stage_jacobian<PFx, PFu, PB2>(fx, fu, b2, h2, &b3);
  }
  xs = plus_scaled(x, h, k3);
  if (!f(xs, u, &k4, px, pu)) return false;
  const real_t h6 = h / R(6);
  if constexpr (kJac) {
    auv::stage_jacobian<PFx, PFx, PA3>(fx, fx, a3, h, &a4);
    auv::stage_jacobian<PFx, PFu, PB3>(fx, fu, b3, h, &b4);
    combine<true, PA2, PA3, PA4>(a1, a2, a3, a4, h6, A);
    combine<false, PB2, PB3, PB4>(b1, b2, b3, b4, h6, B);
  }
  for (int i = 0; i < NX; ++i) {
    (*xn)[i] = x[i] + h6 * (k1[i] + R(2) * k2[i] + R(2) * k3[i] + k4[i]);
  }
  return true;
}

}  // namespace rk4_detail

template <int NX, int NU, class Field = DenseField<NX, NU>, class F>
bool rk4_step(const F& f, const Eigen::Matrix<real_t, NX, 1>& x,
              const Eigen::Matrix<real_t, NU, 1>& u, real_t h, Eigen::Matrix<real_t, NX, 1>* xn,
              Eigen::Matrix<real_t, NX, NX>* A, Eigen::Matrix<real_t, NX, NU>* B) {
  if (A != nullptr && B != nullptr) {
    return rk4_detail::rk4_step<true, NX, NU, Field>(f, x, u, h, xn, A, B);
  }
  return rk4_detail::rk4_step<false, NX, NU, Field>(f, x, u, h, xn, nullptr, nullptr);
}

}  // namespace auv
