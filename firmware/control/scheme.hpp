// The control schemes a vehicle can run, selected by configuration (scenario / parameter
// command). Names are the scenario-file spellings.
#pragma once

#include <cstdint>
#include <cstring>

namespace auv {

enum class Scheme : std::uint8_t {
  kBackstepping = 0,       // saturated backstepping laws (14) + (21): the fallback, first loop
  kHierarchicalDlmpc = 1,  // scheme (a): FFTESO + position-layer and velocity-layer DLMPC
  kConventionalDlmpc = 2,  // scheme (b): single-layer DLMPC [30] on the full dynamics + LESO
  kAstasmc = 3,            // scheme (c): adaptive super-twisting sliding mode [23]
};

// The schemes compiled into this build: bit s of AUV_SCHEME_MASK for Scheme value s (CMake
// option AUV_SCHEMES). Backstepping is always in, it is every scheme's fallback. A scheme left
// out has no workspace in FormationController and configure() refuses it, so an MCU image can
// carry only scheme (a) and the fallback.
#ifndef AUV_SCHEME_MASK
#define AUV_SCHEME_MASK 0xF
#endif
inline constexpr unsigned kCompiledSchemeMask = (AUV_SCHEME_MASK) | 1u;
constexpr bool scheme_compiled(Scheme s) {
  return ((kCompiledSchemeMask >> static_cast<unsigned>(s)) & 1u) != 0;
}

inline constexpr Scheme kAllSchemes[] = {Scheme::kBackstepping, Scheme::kHierarchicalDlmpc,
                                         Scheme::kConventionalDlmpc, Scheme::kAstasmc};

inline constexpr const char* scheme_name(Scheme s) {
  switch (s) {
    case Scheme::kBackstepping:
      return "backstepping";
    case Scheme::kHierarchicalDlmpc:
      return "hierarchical_dlmpc";
    case Scheme::kConventionalDlmpc:
      return "conventional_dlmpc";
    case Scheme::kAstasmc:
      return "astasmc";
  }
  return "unknown";
}

// Parses a scheme name; returns false (and leaves *out alone) for an unknown name.
inline bool parse_scheme(const char* name, Scheme* out) {
  for (Scheme s : kAllSchemes) {
    if (std::strcmp(name, scheme_name(s)) == 0) {
      *out = s;
      return true;
    }
  }
  return false;
}

// The known names, for error messages.
inline constexpr const char* kSchemeNames =
    "backstepping, hierarchical_dlmpc, conventional_dlmpc, astasmc";

}  // namespace auv
