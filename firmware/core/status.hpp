// Status values returned by the core. Errors are values, never exceptions or exits.
#pragma once

#include <cstdint>

namespace auv {

enum class Status : std::uint8_t {
  kOk = 0,
  kInvalidArgument,  // a parameter is outside its documented range
  kNonFinite,        // NaN or Inf in the data handed to the core
  kCapacity,         // a compile-time maximum would be exceeded
  kSingular,         // a matrix that must be invertible is not (e.g. |theta| = pi/2)
  kNotReady,         // required input (navigation sample, configuration) not yet received
  kUnsupported,      // not compiled into this build (e.g. a scheme outside AUV_SCHEMES)
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kInvalidArgument:
      return "invalid argument";
    case Status::kNonFinite:
      return "non-finite value";
    case Status::kCapacity:
      return "capacity exceeded";
    case Status::kSingular:
      return "singular";
    case Status::kNotReady:
      return "not ready";
    case Status::kUnsupported:
      return "not in this build";
  }
  return "unknown";
}

}  // namespace auv
