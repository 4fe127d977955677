// Settings of one disturbance observer and the configuration-time checks on them.
#pragma once

#include <cstdint>

#include "firmware/core/config.hpp"
#include "firmware/observer/observer_kind.hpp"

namespace auv {

struct ObserverSettings {
  ObserverKind kind = ObserverKind::kFftes;
  // Finite-time kinds (Table 2): alpha1 in (2/3, 1), beta_k > 0, beta3 < 2 alpha1 beta1 beta2.
  real_t alpha1 = R(0.75);
  real_t beta1 = R(0.8);
  real_t beta2 = R(0.7);
  real_t beta3 = R(0.2);
  // Linear ESO: bandwidth parametrisation (Gao 2003), gains (3 w, 3 w^2, w^3), all poles at -w.
  real_t leso_bandwidth = R(1.0);  // rad/s
  // Expected navigation period (s) and the gap, in periods, after which the observer is
  // re-initialised from the next measurement instead of integrating across the gap.
  real_t nav_period = R(0.02);
  real_t max_gap_periods = R(5);
};

// Result of the configuration check: one value per check, so the caller can say which failed.
enum class ObserverCheck : std::uint8_t {
  kOk = 0,
  kUnknownKind,
  kNonFinite,                 // a setting is NaN or Inf
  kBeta1NotPositive,          // beta1 > 0
  kBeta2NotPositive,          // beta2 > 0
  kBeta3NotPositive,          // beta3 > 0
  kAlpha1OutOfRange,          // alpha1 in (2/3, 1)
  kBeta3TooLarge,             // beta3 < 2 alpha1 beta1 beta2 (Appendix A)
  kLesoBandwidthNotPositive,  // leso_bandwidth > 0
  kNavPeriodNotPositive,      // nav_period > 0
  kGapTooShort,               // max_gap_periods >= 1
};

constexpr const char* to_string(ObserverCheck c) {
  switch (c) {
    case ObserverCheck::kOk:
      return "ok";
    case ObserverCheck::kUnknownKind:
      return "observer kind: unknown value";
    case ObserverCheck::kNonFinite:
      return "observer settings: every value must be finite";
    case ObserverCheck::kBeta1NotPositive:
      return "beta1: must be > 0";
    case ObserverCheck::kBeta2NotPositive:
      return "beta2: must be > 0";
    case ObserverCheck::kBeta3NotPositive:
      return "beta3: must be > 0";
    case ObserverCheck::kAlpha1OutOfRange:
      return "alpha1: must lie in the open interval (2/3, 1)";
    case ObserverCheck::kBeta3TooLarge:
      return "beta3: must be < 2 alpha1 beta1 beta2 (Appendix A)";
    case ObserverCheck::kLesoBandwidthNotPositive:
      return "leso_bandwidth: must be > 0";
    case ObserverCheck::kNavPeriodNotPositive:
      return "nav_period: must be > 0";
    case ObserverCheck::kGapTooShort:
      return "max_gap_periods: must be >= 1";
  }
  return "unknown";
}

// Checks the settings for their kind (the finite-time gains only for the finite-time kinds, the
// bandwidth only for the LESO). Kind none accepts any gains.
ObserverCheck check(const ObserverSettings& s);

}  // namespace auv
