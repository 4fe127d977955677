// The disturbance observers a vehicle can run, selected by configuration (scenario key
// observer.kind). Names are the scenario-file spellings. See docs/observer.md.
#pragma once

#include <cstdint>
#include <cstring>

namespace auv {

enum class ObserverKind : std::uint8_t {
  kNone = 0,             // no observer: tau_d_hat = 0
  kFftes = 1,            // the paper's fast finite-time ESO (8) (default)
  kFtesHomogeneous = 2,  // stand-in for [19]: conventional homogeneous FTESO (Perruquetti 2008)
  kFtesThirdOrder = 3,   // stand-in for [31]: (8) without its added linear terms
  kLeso = 4,             // linear third-order ESO (scheme (b), [30])
};

inline constexpr ObserverKind kAllObserverKinds[] = {
    ObserverKind::kNone, ObserverKind::kFftes, ObserverKind::kFtesHomogeneous,
    ObserverKind::kFtesThirdOrder, ObserverKind::kLeso};

inline constexpr const char* observer_kind_name(ObserverKind k) {
  switch (k) {
    case ObserverKind::kNone:
      return "none";
    case ObserverKind::kFftes:
      return "fftes";
    case ObserverKind::kFtesHomogeneous:
      return "ftes_homogeneous";
    case ObserverKind::kFtesThirdOrder:
      return "ftes_third_order";
    case ObserverKind::kLeso:
      return "leso";
  }
  return "unknown";
}

// Parses an observer name; returns false (and leaves *out alone) for an unknown name.
inline bool parse_observer_kind(const char* name, ObserverKind* out) {
  for (ObserverKind k : kAllObserverKinds) {
    if (std::strcmp(name, observer_kind_name(k)) == 0) {
      *out = k;
      return true;
    }
  }
  return false;
}

// The known names, for error messages.
inline constexpr const char* kObserverKindNames =
    "none, fftes, ftes_homogeneous, ftes_third_order, leso";

}  // namespace auv
