// Everything one vehicle's controller is configured with. Plain data, copied in at init.
#pragma once

#include <cstdint>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/backstepping.hpp"
#include "firmware/control/scheme.hpp"
#include "firmware/core/config.hpp"
#include "firmware/formation/formation.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/observer/observer_settings.hpp"
#include "firmware/reference/helix.hpp"

namespace auv {

// Box limits (Section 5.1) and the state box (11d) of the position layer.
struct Limits {
  Vec5 nu_max;   // |nu_k| <= nu_max_k: 2, 1.2, 0.7 m/s, 0.1, 0.3 rad/s
  Vec5 tau_max;  // |tau_k| <= tau_max_k: 500 N (N m)
  real_t z_min;  // depth box (m), z up as in (27)
  real_t z_max;
  real_t theta_max;  // |theta| <= theta_max (rad), keeps J invertible
};

// MPC weights of Table 2 (diagonals). Used by the DLMPC layers.
struct MpcWeights {
  Vec5 q1;   // Q_i1 tracking
  Vec5 qij;  // Q_ij formation
  Vec5 q2;   // Q_i2 velocity tracking
  Vec5 r1;   // R_i1
  Vec5 r2;   // R_i2
};

// Observer gains of Table 2.
struct ObserverGains {
  real_t alpha1;
  real_t beta1;
  real_t beta2;
  real_t beta3;
};

struct ControllerConfig {
  std::uint8_t vehicle_index = 0;  // 0-based
  Scheme scheme = Scheme::kBackstepping;
  VehicleParams nominal{};     // M*, C*, D* come from here
  HelixParams reference{};     // the virtual leader's trajectory (27)
  Vec5 offset = Vec5::Zero();  // d_ir
  NeighbourSet neighbours{};
  BacksteppingGains gains{};
  MpcWeights weights{};
  ObserverGains observer{};
  ObserverKind observer_kind = ObserverKind::kFftes;  // docs/observer.md
  real_t leso_bandwidth = R(1.0);                     // rad/s, kind leso only
  Limits limits{};
  time_us control_period = 100000;  // h = 0.1 s
  time_us nav_period = 20000;       // navigation samples at 50 Hz
  std::uint8_t horizon = static_cast<std::uint8_t>(kDefaultHorizon);
  AstasmcGains astasmc = astasmc_gains_default();  // scheme (c) only
};

// The observer's settings as configured (gains, kind, nav period). check() of the result says
// which observer gain check a configuration fails.
ObserverSettings observer_settings(const ControllerConfig& c);

// Checks ranges that every scheme relies on (positive gains and limits, horizon, periods).
Status validate(const ControllerConfig& c);

}  // namespace auv
