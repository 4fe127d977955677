// One vehicle's formation controller: the periodic core of the firmware.
//
// Reactive and allocation-free: the caller owns this object (static or on its stack), feeds
// it navigation samples and neighbours' broadcasts as they arrive, and calls step() every
// control period h. step() only copies in, computes and fills the caller's output.
//
// The fallback: the bounded backstepping laws (14) + (21), run on the fallback observer (the
// observer the backstepping scheme is configured with). step() applies it for the step when
// an MPC layer fails numerically (diag.mpc_fallback), step_fallback() when the caller wants it
// (neighbours silent). When the scheme's observer is of the same kind (every scheme but (b)
// with its LESO) the two are one object; otherwise the fallback observer is updated beside it
// on every navigation sample. Either way its state lives outside the scheme's workspace and
// stays valid when the scheme fails.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>
#include <variant>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/controller_config.hpp"
#include "firmware/control/mpc/conventional_dlmpc.hpp"
#include "firmware/control/mpc/hierarchical_dlmpc.hpp"
#include "firmware/core/status.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/observer/disturbance_observer.hpp"

namespace auv {

// What a step computed besides the command, for the status message and for tests.
struct StepDiagnostics {
  Status status = Status::kOk;
  Scheme scheme = Scheme::kBackstepping;
  Vec5 eta_error = Vec5::Zero();        // eta - eta_ir (angles wrapped)
  Vec5 nu_desired = Vec5::Zero();       // nu_d handed to the velocity loop
  Vec5 tau_disturbance = Vec5::Zero();  // tau_d_hat used (zero without an observer)
  Vec5 d_hat = Vec5::Zero();            // observer's earth-frame estimate d_hat (z3)
  real_t v_p = 0;                       // (12)
  real_t v_v = 0;                       // (19)
  real_t v_p_rate_cmd = 0;              // (13) with the commanded nu_d
  real_t v_p_rate_bound = 0;            // right side of (16) with the bounded virtual law
  real_t v_v_rate_cmd = 0;              // velocity part of (20) with the commanded tau
  real_t v_v_rate_bound = 0;            // right side of (23) with the bounded virtual law
  real_t nu_scale = 1;                  // s of the bounded position law
  real_t tau_scale = 1;                 // s of the bounded velocity law
  std::uint16_t iterations = 0;         // solver iterations (0 for non-MPC schemes)
  std::uint8_t solver_status = 0;
  // Hierarchical DLMPC: per-layer solver statistics (iterations = sum of both layers' QP
  // iterations, solver_status = position status | velocity status << 4, see SolverStatus).
  SolverStats mpc_position{};
  SolverStats mpc_velocity{};
  bool mpc_fallback = false;  // a layer failed numerically: the backstepping laws were applied
};

struct ControlOutput {
  ForceCommand command;      // tau to apply for [t, t + h), inside the force box
  TrajectoryBroadcast plan;  // own predicted eta trajectory for the neighbours
  StepDiagnostics diag;
};

class FormationController {
 public:
  // Copies and validates the configuration, clears all state.
  Status configure(const ControllerConfig& config);
  // Forgets every estimate and received broadcast (start-up, after a dropout).
  void reset();

  // A navigation sample (at the navigation rate). Non-finite samples are rejected.
  Status on_nav(const NavSolution& nav);
  // A neighbour's broadcast; ignored (kInvalidArgument) if the sender is not a neighbour.
  Status on_trajectory(const TrajectoryBroadcast& broadcast);
  // Removes neighbour slot k's broadcast from the cost (its link timed out, see
  // NeighbourLiveness); its next broadcast brings it back. Out-of-range k is ignored.
  void drop_neighbour(std::uint8_t k) {
    if (k < kMaxNeighbours) have_neighbour_plan_[k] = false;
  }
  bool has_neighbour_plan(std::uint8_t k) const {
    return k < kMaxNeighbours && have_neighbour_plan_[k];
  }
  // Force actually applied since the last call (what the thrusters delivered).
  void on_applied_force(const Vec5& tau) { applied_tau_ = tau; }
  // A reduced compute budget: both MPC layers' outer and inner iteration caps at most `caps`
  // from the next step on (0: the configured caps again). The fault campaign's solver_caps.
  void set_solver_caps(std::uint16_t caps);

  // Replaces the virtual leader's path and the formation changes from the next step on (an
  // uploaded mission, checked by check_mission against this configuration). Copied in place,
  // nothing reallocated; the estimates, the solvers' warm starts and the neighbours' plans are
  // kept (the Lyapunov laws work on the error to whatever reference the step samples). The
  // changes blend from the configured offset d_ir and relative offsets, as configured ones do.
  // kInvalidArgument (and nothing changed) if either fails its check.
  Status replace_mission(const ReferencePath& path, const OffsetSchedule& changes);

  // One control step at time t. Needs at least one navigation sample.
  Status step(time_us t, ControlOutput* out);
  // One step of the fallback laws (bounded backstepping on the fallback observer), whatever
  // the configured scheme. Needs at least one navigation sample.
  Status step_fallback(time_us t, ControlOutput* out);

  const ControllerConfig& config() const { return config_; }
  const DisturbanceObserver& observer() const { return observer_; }
  // The observer the fallback laws use (observer() itself unless the kinds differ).
  const DisturbanceObserver& fallback_observer() const {
    return fallback_shares_observer_ ? observer_ : fallback_observer_;
  }
  // The hierarchical DLMPC's problems and solutions of the last step (tests, benchmarks).
  using Dlmpc = HierarchicalDlmpc<static_cast<int>(kDefaultHorizon)>;
  // nullptr unless the configured scheme is hierarchical_dlmpc.
  const Dlmpc* dlmpc() const { return scheme_if<Dlmpc>(); }
  using ConvDlmpc = ConventionalDlmpc<static_cast<int>(kDefaultHorizon)>;
  // nullptr unless the configured scheme is conventional_dlmpc.
  const ConvDlmpc* conventional_dlmpc() const { return scheme_if<ConvDlmpc>(); }

 private:
  // A scheme left out of the build (AUV_SCHEMES) holds an empty placeholder in the variant.
  template <Scheme S>
  struct Absent {};
  template <Scheme S, class T>
  using Slot = std::conditional_t<scheme_compiled(S), T, Absent<S>>;
  using SchemeState =
      std::variant<std::monostate, Slot<Scheme::kHierarchicalDlmpc, Dlmpc>,
                   Slot<Scheme::kConventionalDlmpc, ConvDlmpc>, Slot<Scheme::kAstasmc, AstasmcLaw>>;
  template <class T>
  static constexpr bool kHolds = std::is_same_v<T, Slot<Scheme::kHierarchicalDlmpc, Dlmpc>> ||
                                 std::is_same_v<T, Slot<Scheme::kConventionalDlmpc, ConvDlmpc>> ||
                                 std::is_same_v<T, Slot<Scheme::kAstasmc, AstasmcLaw>>;
  template <class T>
  T* scheme_if() {
    if constexpr (kHolds<T>) {
      return std::get_if<T>(&scheme_state_);
    } else {
      return nullptr;
    }
  }
  template <class T>
  T* scheme_emplace() {
    if constexpr (kHolds<T>) {
      return &scheme_state_.template emplace<T>();
    } else {
      return nullptr;
    }
  }
  template <class T>
  const T* scheme_if() const {
    if constexpr (kHolds<T>) {
      return std::get_if<T>(&scheme_state_);
    } else {
      return nullptr;
    }
  }

  Status step_backstepping(time_us t, const DisturbanceObserver& obs, ControlOutput* out);
  Status step_astasmc(time_us t, ControlOutput* out);
  Status step_hierarchical_dlmpc(time_us t, ControlOutput* out);
  Status step_conventional_dlmpc(time_us t, ControlOutput* out);
  MpcInput mpc_input(time_us t) const;
  Status mpc_fallback(time_us t, const SolverStats& position, const SolverStats& velocity,
                      ControlOutput* out);
  // Body-frame lumped disturbance estimate tau_d_hat for the prediction models and laws
  // (zero for observer kind none or before the first navigation sample).
  Vec5 disturbance_estimate() const { return observer_.tau_d_hat(); }
  // The diagnostics every step reports the same way (scheme, d_hat, tau_d_hat used).
  void fill_common_diagnostics(Scheme scheme, bool uses_estimate, const DisturbanceObserver& obs,
                               StepDiagnostics* d) const;
  void publish_plan(time_us t, const std::array<Vec5, kDefaultHorizon + 1>& eta_plan,
                    TrajectoryBroadcast* plan) const;
  void rollout_kinematics(time_us t, const Vec5& nu_d, TrajectoryBroadcast* plan) const;

  void update_relative_offsets(time_us t);

  ControllerConfig config_{};
  std::array<Vec5, kMaxNeighbours> relative0_{};  // d_ij before the first formation change
  MpcSettings configured_mpc_{};                  // the caps set_solver_caps(0) restores
  Model model_{};
  bool configured_ = false;
  bool have_nav_ = false;
  NavSolution nav_{};
  Vec5 applied_tau_ = Vec5::Zero();
  DisturbanceObserver observer_{};
  DisturbanceObserver fallback_observer_{};  // updated only if !fallback_shares_observer_
  bool fallback_shares_observer_ = true;
  std::array<TrajectoryBroadcast, kMaxNeighbours> neighbour_plan_{};
  std::array<bool, kMaxNeighbours> have_neighbour_plan_{};
  // The state of the one scheme this vehicle runs: the solvers' workspaces share the storage,
  // so the controller's static memory is the largest scheme's, not the sum (std::variant holds
  // it in place, no heap; only get_if is used, which has no throwing path).
  SchemeState scheme_state_{};
};

}  // namespace auv
