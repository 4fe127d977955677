#include "firmware/observer/observer_settings.hpp"

#include <cmath>

namespace auv {

ObserverCheck check(const ObserverSettings& s) {
  switch (s.kind) {
    case ObserverKind::kNone:
    case ObserverKind::kFftes:
    case ObserverKind::kFtesHomogeneous:
    case ObserverKind::kFtesThirdOrder:
    case ObserverKind::kLeso:
      break;
    default:
      return ObserverCheck::kUnknownKind;
  }
  if (s.kind == ObserverKind::kNone) return ObserverCheck::kOk;
  if (!std::isfinite(s.nav_period) || !std::isfinite(s.max_gap_periods)) {
    return ObserverCheck::kNonFinite;
  }
  if (!(s.nav_period > R(0))) return ObserverCheck::kNavPeriodNotPositive;
  if (!(s.max_gap_periods >= R(1))) return ObserverCheck::kGapTooShort;
  if (s.kind == ObserverKind::kLeso) {
    if (!std::isfinite(s.leso_bandwidth)) return ObserverCheck::kNonFinite;
    if (!(s.leso_bandwidth > R(0))) return ObserverCheck::kLesoBandwidthNotPositive;
    return ObserverCheck::kOk;
  }
  if (!std::isfinite(s.alpha1) || !std::isfinite(s.beta1) || !std::isfinite(s.beta2) ||
      !std::isfinite(s.beta3)) {
    return ObserverCheck::kNonFinite;
  }
  if (!(s.beta1 > R(0))) return ObserverCheck::kBeta1NotPositive;
  if (!(s.beta2 > R(0))) return ObserverCheck::kBeta2NotPositive;
  if (!(s.beta3 > R(0))) return ObserverCheck::kBeta3NotPositive;
  if (!(s.alpha1 > R(2) / R(3) && s.alpha1 < R(1))) return ObserverCheck::kAlpha1OutOfRange;
  if (!(s.beta3 < R(2) * s.alpha1 * s.beta1 * s.beta2)) return ObserverCheck::kBeta3TooLarge;
  return ObserverCheck::kOk;
}

}  // namespace auv
