// Fixed-size typedef block and the data of one optimal control problem (OCP) of the form
//
//   min  sum_{k=1..N} l_k(x_k) + sum_{k=0..N-1} |u_k - u_ref,k|^2_R
//   s.t. x_{k+1} = F(x_k, u_k), x_0 given,
//        u_lo <= u_k <= u_hi,  u0_lo <= u_0 <= u0_hi,
//        a^T u_0 <= b  (the Lyapunov constraint on the first input),
//        x_lo <= x_k <= x_hi  (k = 2..N), x1_lo <= x_1 <= x1_hi
//        (state boxes by an augmented Lagrangian, see state_box_lagrangian.hpp).
//
// l_k and F come from a problem class (static polymorphism, see gn_sqp.hpp for the concept);
// everything else is data in OcpData. Sizes are template parameters, so the position layer
// (5, 5, N), the velocity layer (5, 5, N) and scheme (b)'s single layer (10, 5, N) are three
// instantiations of the same code.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"

namespace auv {

template <int NX_, int NU_, int N_>
struct OcpDims {
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  static constexpr int N = N_;
  using X = Eigen::Matrix<real_t, NX, 1>;
  using U = Eigen::Matrix<real_t, NU, 1>;
  using MXX = Eigen::Matrix<real_t, NX, NX>;
  using MXU = Eigen::Matrix<real_t, NX, NU>;
  using MUX = Eigen::Matrix<real_t, NU, NX>;
  using MUU = Eigen::Matrix<real_t, NU, NU>;
  using XTraj = std::array<X, N + 1>;  // x_0 .. x_N
  using UTraj = std::array<U, N>;      // u_0 .. u_{N-1}
};

// The dimension and type names of the dims D, declared inside a class templated on it (the
// solver parts use them unqualified; names of a dependent base class would need qualifying).
#define AUV_OCP_DIM_NAMES(D)       \
  static constexpr int NX = D::NX; \
  static constexpr int NU = D::NU; \
  static constexpr int N = D::N;   \
  using X = typename D::X;         \
  using U = typename D::U;         \
  using MXX = typename D::MXX;     \
  using MXU = typename D::MXU;     \
  using MUX = typename D::MUX;     \
  using MUU = typename D::MUU;     \
  using XTraj = typename D::XTraj; \
  using UTraj = typename D::UTraj

template <class D>
struct OcpData {
  typename D::X x0;
  typename D::UTraj u_ref;     // input term target (feed-forward, or zero for the literal form)
  typename D::U r;             // input weight diagonal R
  typename D::U u_lo, u_hi;    // input box (every stage)
  typename D::U u0_lo, u0_hi;  // box of the first input, inside u_lo..u_hi (equal to it, or
                               // tightened, e.g. the velocity layer's one-step velocity box)
  typename D::X x_lo, x_hi;    // state box of x_2..x_N (+-inf components: unbounded)
  typename D::X x1_lo, x1_hi;  // box of x_1 (equal to it, or tightened: velocity layer)
  typename D::U a;             // Lyapunov halfspace a^T u_0 <= b
  real_t b;
};

// Multipliers of the state box x_lo <= x_k <= x_hi, k = 1..N (index k - 1), both >= 0.
template <class D>
struct StateMultipliers {
  std::array<typename D::X, D::N> hi{}, lo{};
};

// The solver's output and warm start: u on entry is the initial guess.
template <class D>
struct OcpSolution {
  typename D::UTraj u;
  typename D::XTraj x;    // rollout of u from x0 with the prediction model
  real_t lambda = 0;      // halfspace multiplier
  StateMultipliers<D> y;  // state-box multipliers (warm-started with u)
  bool valid = false;     // u (and the multipliers) hold a usable warm start
};

// Everything a solve needs besides the settings, data and solution: linearisation, Riccati
// factors and QP iterates. Its size is the solver's static memory. The face bookkeeping (the
// flags below) is read before a solve writes it (set_face compares the new state face with the
// last one), so it has a defined initial state however the workspace is created: "no state-box
// term active, nothing held, no factors kept". The numeric arrays are always written first.
template <class D>
struct OcpWorkspace {
  std::array<typename D::MXX, D::N> A;
  std::array<typename D::MXU, D::N> B;
  // Exact unit columns of A[k] (unit_columns.hpp), set with each linearisation
  // (single_shooting.hpp); 0 (dense) is always correct.
  std::array<std::uint16_t, D::N> a_unit{};
  std::array<typename D::MUX, D::N> K;       // Riccati feedback of the current face
  std::array<typename D::U, D::N> kff;       // Riccati feed-forward of the current face
  std::array<typename D::X, D::N + 1> qd_t;  // tracking-cost Hessian diagonal at x_k
  std::array<typename D::X, D::N + 1> qg_t;  // tracking-cost gradient at x_k
  std::array<std::array<bool, D::NX>, D::N + 1> box_hi_on{}, box_lo_on{};  // the state face
  // (its quadratic model: state_box_lagrangian.hpp, face_model)
  const typename D::XTraj* xbar = nullptr;  // linearisation point (states of the iterate)
  const StateMultipliers<D>* y = nullptr;   // state-box multipliers of the iterate
  real_t rho = 0;                           // augmented-Lagrangian penalty parameter
  // State-box offsets y + rho g at xbar of x_1..x_N (upper, lower side; -inf if unbounded), set
  // with each linearisation (state_box_lagrangian.hpp, set_offsets).
  std::array<typename D::X, D::N> box_t0_hi, box_t0_lo;
  std::array<typename D::U, D::N> rg;  // input-cost gradient at u_k
  typename D::UTraj du, du_trial, du_newton, grad, w_lambda, dlo, dhi, fix_value;
  typename D::UTraj u_trial;
  typename D::XTraj x_trial, dx;
  std::array<std::array<bool, D::NU>, D::N> fixed{};  // the input face: inputs held
  // Riccati factors kept between the factorisations of one QP (masked_riccati.hpp): a stage
  // whose face and all later stages' faces are unchanged keeps its K, kff and value function.
  std::array<typename D::MXX, D::N - 1> P_fact;  // value-function Hessian P_k at index k - 1
  std::array<typename D::X, D::N - 1> p_fact;    // value-function gradient p_k at index k - 1
  std::array<std::array<std::uint8_t, D::NU>, D::N> face_fact{};  // input face each stage was
                                                                  // factorised on
  int face_top = -1;        // highest stage whose state face changed since the last factorisation
  bool fact_valid = false;  // the kept factors belong to the current QP data
  real_t damping = 0;       // Levenberg-Marquardt damping added to the input Hessian (gn_sqp.hpp)
};

}  // namespace auv
