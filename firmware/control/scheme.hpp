// The control schemes a vehicle can run, selected by configuration (scenario / parameter
// command). Names are the scenario-file spellings.
#pragma once

#include <cstdint>
#include <cstring>

namespace auv {

enum class Scheme : std::uint8_t {
  kBackstepping = 0,  // saturated backstepping laws (14) + (21): the fallback, first loop
};

inline constexpr const char* scheme_name(Scheme s) {
  switch (s) {
    case Scheme::kBackstepping:
      return "backstepping";
  }
  return "unknown";
}

// Parses a scheme name; returns false (and leaves *out alone) for an unknown name.
inline bool parse_scheme(const char* name, Scheme* out) {
  static constexpr Scheme kAll[] = {Scheme::kBackstepping};
  for (Scheme s : kAll) {
    if (std::strcmp(name, scheme_name(s)) == 0) {
      *out = s;
      return true;
    }
  }
  return false;
}

// Comma-separated list of known names, for error messages.
inline constexpr const char* kSchemeNames = "backstepping";

}  // namespace auv
