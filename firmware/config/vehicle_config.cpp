#include "firmware/config/vehicle_config.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "firmware/config/toml_lite.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/control/scheme.hpp"
#include "firmware/observer/observer_kind.hpp"
#include "firmware/reference/helix.hpp"
#include "firmware/reference/path.hpp"

namespace auv::config {
namespace {

constexpr double kPi = 3.14159265358979323846;

enum class Sign : std::uint8_t { kAny, kPositive, kNonNegative };

// The state of one read: the configuration being built (a copy: the caller's is only replaced
// on success), the formation as written (resolved into neighbours after the whole file), and
// the line of each field that a cross-field check may have to name.
struct Reader {
  const char* file = "";
  ConfigError* error = nullptr;
  VehicleConfig cfg{};

  const char* table = "";
  const char* key = "";
  unsigned line = 0;

  std::size_t fleet = kPaperVehicleCount;
  double offsets[kMaxVehicles][5] = {};
  double adjacency[kMaxVehicles][kMaxVehicles] = {};
  std::size_t adjacency_rows = kPaperVehicleCount;
  bool have_offsets = false, have_adjacency = false;
  unsigned offsets_line = 0, adjacency_line = 0, number_line = 0, data_bitrate_line = 0;
  unsigned z_max_line = 0, beta3_line = 0, control_period_line = 0, alpha_line = 0;
  unsigned rate_line = 0;  // reference.period or reference.angular_rate
  // [path]: a route as a mission computer describes it, compiled in finish().
  RouteSpec route{};
  bool have_path = false, have_cruise = false, have_start = false;
  unsigned path_line = 0, reference_line = 0;
  bool data_bitrate_set = false;

  bool fail(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
    char text[ConfigError::kMaxMessage];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    set_error(error, file, line, "field '%s%s%s': %s", table, table[0] ? "." : "", key, text);
    return false;
  }
  // A cross-field check failing on field `name` written at `at` (0: not in the file).
  bool fail_at(unsigned at, const char* name, const char* fmt, ...)
      __attribute__((format(printf, 4, 5))) {
    char text[ConfigError::kMaxMessage];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    set_error(error, file, at, "field '%s': %s", name, text);
    return false;
  }

  bool number(const TomlValue& v, double* out) {
    if (v.kind != TomlKind::kInteger && v.kind != TomlKind::kFloat) {
      return fail("expected a number, got %s", toml_kind_name(v.kind));
    }
    if (!std::isfinite(v.number)) return fail("expected a finite number, got %g", v.number);
    *out = v.number;
    return true;
  }
  bool real(const TomlValue& v, real_t* out) {
    double d = 0;
    if (!number(v, &d)) return false;
    *out = static_cast<real_t>(d);
    return true;
  }
  bool positive(const TomlValue& v, real_t* out) {
    double d = 0;
    if (!number(v, &d)) return false;
    if (!(d > 0)) return fail("expected a positive number, got %g", d);
    *out = static_cast<real_t>(d);
    return true;
  }
  // [lo, hi] (or [lo, hi) with open_high).
  bool in_range(const TomlValue& v, double lo, double hi, bool open_high, double* out) {
    double d = 0;
    if (!number(v, &d)) return false;
    if (!(d >= lo) || !(open_high ? d < hi : d <= hi)) {
      return fail("expected a number in [%g, %g%s, got %g", lo, hi, open_high ? ")" : "]", d);
    }
    *out = d;
    return true;
  }
  bool real_in_range(const TomlValue& v, double lo, double hi, bool open_high, real_t* out) {
    double d = 0;
    if (!in_range(v, lo, hi, open_high, &d)) return false;
    *out = static_cast<real_t>(d);
    return true;
  }
  bool integer(const TomlValue& v, std::int64_t lo, std::int64_t hi, std::int64_t* out) {
    if (v.kind != TomlKind::kInteger) {
      return fail("expected an integer, got %s", toml_kind_name(v.kind));
    }
    if (v.integer < lo || v.integer > hi) {
      return fail("expected an integer in [%lld, %lld], got %lld", static_cast<long long>(lo),
                  static_cast<long long>(hi), static_cast<long long>(v.integer));
    }
    *out = v.integer;
    return true;
  }
  bool boolean(const TomlValue& v, bool* out) {
    if (v.kind != TomlKind::kBool)
      return fail("expected true or false, got %s", toml_kind_name(v.kind));
    *out = v.boolean;
    return true;
  }
  bool string(const TomlValue& v) {
    if (v.kind != TomlKind::kString)
      return fail("expected a string, got %s", toml_kind_name(v.kind));
    return true;
  }
  // A duration in seconds, in (0, hi], stored as whole microseconds.
  bool seconds(const TomlValue& v, double hi, time_us* out) {
    double d = 0;
    if (!number(v, &d)) return false;
    if (!(d > 0 && d <= hi)) return fail("expected a duration in (0, %g] s, got %g", hi, d);
    const double us = d * 1e6;
    const double whole = std::floor(us + 0.5);
    if (std::fabs(us - whole) > 1e-6 * us) {
      return fail("expected a whole number of microseconds, got %g s", d);
    }
    *out = static_cast<time_us>(whole);
    return true;
  }
  bool numbers5(const TomlValue& v, Sign sign, double out[5]) {
    if (v.kind != TomlKind::kArray || v.count != 5) {
      if (v.kind == TomlKind::kArray)
        return fail("expected an array of 5 numbers, got %zu", v.count);
      return fail("expected an array of 5 numbers, got %s", toml_kind_name(v.kind));
    }
    for (std::size_t k = 0; k < 5; ++k) {
      const double d = v.numbers[k];
      if (!std::isfinite(d)) return fail("element %zu: expected a finite number, got %g", k, d);
      if (sign == Sign::kPositive && !(d > 0))
        return fail("element %zu: expected > 0, got %g", k, d);
      if (sign == Sign::kNonNegative && !(d >= 0)) {
        return fail("element %zu: expected >= 0, got %g", k, d);
      }
      out[k] = d;
    }
    return true;
  }
  // [[a, b], ...]: 1 to max rows of 2 finite numbers.
  template <std::size_t N>
  bool pairs(const TomlValue& v, std::array<real_t, N>* a, std::array<real_t, N>* b,
             std::uint8_t* count) {
    static_assert(N <= kMaxTomlRows, "the rows fit one TOML array");
    const std::size_t max = N;
    if (v.kind != TomlKind::kArrayOfArrays || v.row_count == 0 || v.row_count > max) {
      return fail("expected 1 to %zu rows of 2 numbers, got %s", max, toml_kind_name(v.kind));
    }
    for (std::size_t i = 0; i < v.row_count; ++i) {
      if (v.row_length[i] != 2) {
        return fail("row %zu: expected 2 numbers, got %zu", i, v.row_length[i]);
      }
      const double x = v.numbers[v.row_start[i]], y = v.numbers[v.row_start[i] + 1];
      if (!std::isfinite(x) || !std::isfinite(y)) {
        return fail("row %zu: expected finite numbers", i);
      }
      (*a)[i] = static_cast<real_t>(x);
      (*b)[i] = static_cast<real_t>(y);
    }
    *count = static_cast<std::uint8_t>(v.row_count);
    return true;
  }
  bool vec5(const TomlValue& v, Sign sign, Vec5* out) {
    double d[5];
    if (!numbers5(v, sign, d)) return false;
    for (int k = 0; k < 5; ++k) (*out)[k] = static_cast<real_t>(d[k]);
    return true;
  }
};

using Apply = bool (*)(Reader&, const TomlValue&);
struct Field {
  const char* table;
  const char* key;
  Apply apply;
};

ControllerConfig& ctl(Reader& r) {
  return r.cfg.app.controller;
}

// A [path] key: marks the file as giving a route instead of the helix of [reference].
bool path_key(Reader& r) {
  r.have_path = true;
  if (r.path_line == 0) r.path_line = r.line;
  return true;
}

bool non_negative(Reader& r, const TomlValue& v, real_t* out) {
  double d = 0;
  if (!r.number(v, &d)) return false;
  if (!(d >= 0)) return r.fail("expected a number >= 0, got %g", d);
  *out = static_cast<real_t>(d);
  return true;
}

// Every key a vehicle file may hold. The apply functions check the value's type and range;
// checks across fields run once the whole file is read (finish()).
const Field kFields[] = {
    // [vehicle]
    {"vehicle", "number",
     [](Reader& r, const TomlValue& v) {
       std::int64_t n = 0;
       if (!r.integer(v, 1, static_cast<std::int64_t>(kMaxVehicles), &n)) return false;
       r.cfg.vehicle_number = static_cast<std::uint8_t>(n);
       r.number_line = r.line;
       return true;
     }},
    {"vehicle", "scheme",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (!parse_scheme(v.string, &ctl(r).scheme)) {
         return r.fail("unknown scheme \"%s\"; expected one of: %s", v.string, kSchemeNames);
       }
       return true;
     }},
    {"vehicle", "autostart", [](Reader& r, const TomlValue& v) { return r.boolean(v, &r.cfg.app.autostart); }},
    // [can]
    {"can", "interface",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       const std::size_t n = std::strlen(v.string);
       if (n == 0 || n > kMaxInterfaceName) {
         return r.fail("expected an interface name of 1 to %zu characters, got \"%s\"",
                       kMaxInterfaceName, v.string);
       }
       for (std::size_t i = 0; i < n; ++i) {
         const char c = v.string[i];
         if (c == '/' || c == ' ' || c == ':' || c == '\t' || c == '\n') {
           return r.fail("expected an interface name without '/', ':' or spaces, got \"%s\"",
                         v.string);
         }
       }
       std::memcpy(r.cfg.can.interface, v.string, n + 1);
       return true;
     }},
    {"can", "mode",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (std::strcmp(v.string, "fd") == 0) {
         r.cfg.can.mode = can::FrameMode::kFd;
       } else if (std::strcmp(v.string, "classic") == 0) {
         r.cfg.can.mode = can::FrameMode::kClassic;
       } else {
         return r.fail("expected \"fd\" or \"classic\", got \"%s\"", v.string);
       }
       return true;
     }},
    {"can", "bitrate",
     [](Reader& r, const TomlValue& v) {
       std::int64_t b = 0;
       if (!r.integer(v, 10000, 1000000, &b)) return false;
       r.cfg.can.bitrate = static_cast<std::uint32_t>(b);
       return true;
     }},
    {"can", "data_bitrate",
     [](Reader& r, const TomlValue& v) {
       std::int64_t b = 0;
       if (!r.integer(v, 10000, 8000000, &b)) return false;
       r.cfg.can.data_bitrate = static_cast<std::uint32_t>(b);
       r.data_bitrate_set = true;
       r.data_bitrate_line = r.line;
       return true;
     }},
    // [realtime]
    {"realtime", "priority",
     [](Reader& r, const TomlValue& v) {
       std::int64_t p = 0;
       if (!r.integer(v, 0, 99, &p)) return false;
       r.cfg.realtime.priority = static_cast<int>(p);
       return true;
     }},
    {"realtime", "cpu",
     [](Reader& r, const TomlValue& v) {
       std::int64_t c = 0;
       if (!r.integer(v, -1, 1023, &c)) return false;
       r.cfg.realtime.cpu = static_cast<int>(c);
       return true;
     }},
    {"realtime", "lock_memory",
     [](Reader& r, const TomlValue& v) { return r.boolean(v, &r.cfg.realtime.lock_memory); }},
    // [timing]
    {"timing", "control_period",
     [](Reader& r, const TomlValue& v) {
       r.control_period_line = r.line;
       return r.seconds(v, 10.0, &ctl(r).control_period);
     }},
    {"timing", "nav_period",
     [](Reader& r, const TomlValue& v) { return r.seconds(v, 10.0, &ctl(r).nav_period); }},
    {"timing", "horizon",
     [](Reader& r, const TomlValue& v) {
       // The solvers' memory is sized for kDefaultHorizon and the broadcast length follows
       // it, so the file may only restate it (as a scenario file may).
       if (v.kind != TomlKind::kInteger) {
         return r.fail("expected an integer, got %s", toml_kind_name(v.kind));
       }
       if (v.integer != static_cast<std::int64_t>(kDefaultHorizon)) {
         return r.fail("expected %u (the MPC horizon is fixed when the firmware is built), got %lld",
                       static_cast<unsigned>(kDefaultHorizon), static_cast<long long>(v.integer));
       }
       ctl(r).horizon = static_cast<std::uint8_t>(kDefaultHorizon);
       return true;
     }},
    {"timing", "nav_timeout",
     [](Reader& r, const TomlValue& v) { return r.seconds(v, 60.0, &r.cfg.app.nav_timeout); }},
    {"timing", "neighbour_timeout",
     [](Reader& r, const TomlValue& v) { return r.seconds(v, 60.0, &r.cfg.app.neighbour_timeout); }},
    {"timing", "recovery_hold",
     [](Reader& r, const TomlValue& v) { return r.seconds(v, 60.0, &r.cfg.app.recovery_hold); }},
    // [reference]: the helix (27)
    {"reference", "radius",
     [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).reference.helix.radius); }},
    {"reference", "period",
     [](Reader& r, const TomlValue& v) {
       if (r.rate_line != 0) {
         return r.fail("give reference.period or reference.angular_rate, not both (angular_rate "
                       "on line %u)",
                       r.rate_line);
       }
       real_t period = 0;
       if (!r.positive(v, &period)) return false;
       ctl(r).reference.helix.angular_rate = static_cast<real_t>(2.0 * kPi / static_cast<double>(period));
       r.rate_line = r.line;
       return true;
     }},
    // The helix's angular rate w itself (rad/s, sign = direction of turn): what a mission
    // computer or the simulator writes when it holds w rather than the period 2 pi / w.
    {"reference", "angular_rate",
     [](Reader& r, const TomlValue& v) {
       if (r.rate_line != 0) {
         return r.fail("give reference.period or reference.angular_rate, not both (period on "
                       "line %u)",
                       r.rate_line);
       }
       double w = 0;
       if (!r.number(v, &w)) return false;
       if (!(w != 0)) return r.fail("expected a non-zero angular rate (rad/s), got %g", w);
       ctl(r).reference.helix.angular_rate = static_cast<real_t>(w);
       r.rate_line = r.line;
       return true;
     }},
    {"reference", "climb_rate",
     [](Reader& r, const TomlValue& v) { return r.real(v, &ctl(r).reference.helix.climb_rate); }},
    {"reference", "centre",
     [](Reader& r, const TomlValue& v) {
       if (v.kind != TomlKind::kArray || v.count != 2) {
         return r.fail("expected an array of 2 numbers, got %s", toml_kind_name(v.kind));
       }
       if (!std::isfinite(v.numbers[0]) || !std::isfinite(v.numbers[1])) {
         return r.fail("expected finite numbers");
       }
       ctl(r).reference.helix.x_centre = static_cast<real_t>(v.numbers[0]);
       ctl(r).reference.helix.y_centre = static_cast<real_t>(v.numbers[1]);
       return true;
     }},
    {"reference", "z0", [](Reader& r, const TomlValue& v) { return r.real(v, &ctl(r).reference.helix.z0); }},
    // [path]: a route of straight legs and smooth turns (firmware/reference/path.hpp) in place
    // of the helix; compiled and checked against [limits] once the whole file is read.
    {"path", "waypoints",
     [](Reader& r, const TomlValue& v) {
       return path_key(r) && r.pairs(v, &r.route.x, &r.route.y, &r.route.count);
     }},
    {"path", "turn_radius",
     [](Reader& r, const TomlValue& v) { return path_key(r) && r.positive(v, &r.route.turn_radius); }},
    {"path", "ramp_length",
     [](Reader& r, const TomlValue& v) {
       return path_key(r) && non_negative(r, v, &r.route.ramp_length);
     }},
    {"path", "cruise_speed",
     [](Reader& r, const TomlValue& v) {
       r.have_cruise = true;
       return path_key(r) && r.positive(v, &r.route.law.cruise_speed);
     }},
    {"path", "start_speed",
     [](Reader& r, const TomlValue& v) {
       r.have_start = true;
       return path_key(r) && non_negative(r, v, &r.route.law.start_speed);
     }},
    {"path", "ramp_time",
     [](Reader& r, const TomlValue& v) {
       return path_key(r) && non_negative(r, v, &r.route.law.ramp_time);
     }},
    {"path", "depth",
     [](Reader& r, const TomlValue& v) {
       return path_key(r) &&
              r.pairs(v, &r.route.depth.s, &r.route.depth.z, &r.route.depth.count);
     }},
    // [formation]
    {"formation", "offsets",
     [](Reader& r, const TomlValue& v) {
       if (v.kind != TomlKind::kArrayOfArrays || v.row_count == 0) {
         return r.fail("expected one [x, y, z, theta, psi] row per vehicle, got %s",
                       toml_kind_name(v.kind));
       }
       for (std::size_t i = 0; i < v.row_count; ++i) {
         if (v.row_length[i] != 5) {
           return r.fail("row %zu: expected 5 numbers, got %zu", i, v.row_length[i]);
         }
         for (std::size_t k = 0; k < 5; ++k) {
           const double d = v.numbers[v.row_start[i] + k];
           if (!std::isfinite(d)) return r.fail("row %zu: expected finite numbers", i);
           r.offsets[i][k] = d;
         }
       }
       r.fleet = v.row_count;
       r.have_offsets = true;
       r.offsets_line = r.line;
       return true;
     }},
    {"formation", "adjacency",
     [](Reader& r, const TomlValue& v) {
       if (v.kind != TomlKind::kArrayOfArrays || v.row_count == 0) {
         return r.fail("expected one row of weights per vehicle, got %s", toml_kind_name(v.kind));
       }
       for (std::size_t i = 0; i < v.row_count; ++i) {
         if (v.row_length[i] != v.row_count) {
           return r.fail("row %zu: expected %zu weights (a square matrix), got %zu", i,
                         v.row_count, v.row_length[i]);
         }
         for (std::size_t j = 0; j < v.row_count; ++j) {
           const double a = v.numbers[v.row_start[i] + j];
           if (!std::isfinite(a) || a < 0) {
             return r.fail("row %zu, element %zu: expected a finite weight >= 0, got %g", i, j, a);
           }
           if (i == j && a != 0) {
             return r.fail("row %zu, element %zu: expected 0 (no self-loop), got %g", i, j, a);
           }
           r.adjacency[i][j] = a;
         }
       }
       r.adjacency_rows = v.row_count;
       r.have_adjacency = true;
       r.adjacency_line = r.line;
       return true;
     }},
    // [model]: the controller's nominal vehicle parameters (set A unless overridden)
    {"model", "set",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (std::strcmp(v.string, "A") != 0) {
         return r.fail("expected \"A\" (the only built-in parameter set), got \"%s\"", v.string);
       }
       return true;
     }},
    {"model", "mass",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).nominal.mass); }},
    {"model", "linear_damping",
     [](Reader& r, const TomlValue& v) {
       return r.vec5(v, Sign::kNonNegative, &ctl(r).nominal.linear_damping);
     }},
    {"model", "quadratic_damping",
     [](Reader& r, const TomlValue& v) {
       return r.vec5(v, Sign::kNonNegative, &ctl(r).nominal.quadratic_damping);
     }},
    {"model", "rigid_mass",
     [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).nominal.rigid_mass); }},
    {"model", "z_g", [](Reader& r, const TomlValue& v) { return r.real(v, &ctl(r).nominal.z_g); }},
    {"model", "z_b", [](Reader& r, const TomlValue& v) { return r.real(v, &ctl(r).nominal.z_b); }},
    // [limits]
    {"limits", "velocity",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).limits.nu_max); }},
    {"limits", "force",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).limits.tau_max); }},
    {"limits", "z_min", [](Reader& r, const TomlValue& v) { return r.real(v, &ctl(r).limits.z_min); }},
    {"limits", "z_max",
     [](Reader& r, const TomlValue& v) {
       r.z_max_line = r.line;
       return r.real(v, &ctl(r).limits.z_max);
     }},
    {"limits", "theta_max",
     [](Reader& r, const TomlValue& v) {
       double d = 0;
       if (!r.in_range(v, 0.0, 1.5, true, &d)) return false;
       if (!(d > 0)) return r.fail("expected a number in (0, 1.5), got %g", d);
       ctl(r).limits.theta_max = static_cast<real_t>(d);
       return true;
     }},
    // [gains]: backstepping gains and the MPC weights (diagonals)
    {"gains", "Kp", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).gains.kp); }},
    {"gains", "Kv", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).gains.kv); }},
    {"gains", "Lambda1",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).gains.lambda1); }},
    {"gains", "Lambda2",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).gains.lambda2); }},
    {"gains", "Q1", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).weights.q1); }},
    {"gains", "Qij", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).weights.qij); }},
    {"gains", "Q2", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).weights.q2); }},
    {"gains", "R1", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).weights.r1); }},
    {"gains", "R2", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).weights.r2); }},
    // [observer]
    {"observer", "kind",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (!parse_observer_kind(v.string, &ctl(r).observer_kind)) {
         return r.fail("unknown observer \"%s\"; expected one of: %s", v.string, kObserverKindNames);
       }
       return true;
     }},
    {"observer", "alpha1",
     [](Reader& r, const TomlValue& v) {
       return r.real_in_range(v, 2.0 / 3.0, 1.0, true, &ctl(r).observer.alpha1);
     }},
    {"observer", "beta1", [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).observer.beta1); }},
    {"observer", "beta2", [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).observer.beta2); }},
    {"observer", "beta3",
     [](Reader& r, const TomlValue& v) {
       r.beta3_line = r.line;
       return r.positive(v, &ctl(r).observer.beta3);
     }},
    {"observer", "leso_bandwidth",
     [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).leso_bandwidth); }},
    // [mpc]: the DLMPC solvers (both layers)
    {"mpc", "max_sqp_iterations",
     [](Reader& r, const TomlValue& v) {
       std::int64_t n = 0;
       if (!r.integer(v, 1, 1000, &n)) return false;
       ctl(r).mpc.position.max_sqp_iterations = static_cast<std::uint16_t>(n);
       ctl(r).mpc.velocity.max_sqp_iterations = static_cast<std::uint16_t>(n);
       return true;
     }},
    {"mpc", "max_qp_iterations",
     [](Reader& r, const TomlValue& v) {
       std::int64_t n = 0;
       if (!r.integer(v, 1, 10000, &n)) return false;
       ctl(r).mpc.position.max_qp_iterations = static_cast<std::uint16_t>(n);
       ctl(r).mpc.velocity.max_qp_iterations = static_cast<std::uint16_t>(n);
       return true;
     }},
    {"mpc", "state_penalty",
     [](Reader& r, const TomlValue& v) {
       real_t p = 0;
       if (!r.positive(v, &p)) return false;
       ctl(r).mpc.position.state_penalty = p;
       ctl(r).mpc.velocity.state_penalty = p;
       return true;
     }},
    {"mpc", "input_cost",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (std::strcmp(v.string, "offset_free") == 0) {
         ctl(r).mpc.literal_input_cost = false;
       } else if (std::strcmp(v.string, "literal") == 0) {
         ctl(r).mpc.literal_input_cost = true;
       } else {
         return r.fail("expected \"offset_free\" or \"literal\", got \"%s\"", v.string);
       }
       return true;
     }},
    {"mpc", "model_uncertainty",
     [](Reader& r, const TomlValue& v) {
       return r.real_in_range(v, 0.0, 10.0, false, &ctl(r).mpc.model_uncertainty);
     }},
    {"mpc", "velocity_margin",
     [](Reader& r, const TomlValue& v) {
       return r.real_in_range(v, 0.0, 0.5, false, &ctl(r).mpc.velocity_margin);
     }},
    {"mpc", "lyapunov_share",
     [](Reader& r, const TomlValue& v) {
       return r.real_in_range(v, 1e-3, 1.0, false, &ctl(r).mpc.lyapunov_share);
     }},
    // [astasmc]: scheme (c)
    {"astasmc", "lambda",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.lambda); }},
    {"astasmc", "mu", [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.mu); }},
    {"astasmc", "alpha_init",
     [](Reader& r, const TomlValue& v) {
       r.alpha_line = r.line;
       return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.alpha_init);
     }},
    {"astasmc", "alpha_min",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.alpha_min); }},
    {"astasmc", "alpha_max",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.alpha_max); }},
    {"astasmc", "v_max",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).astasmc.v_max); }},
    {"astasmc", "omega1", [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).astasmc.omega1); }},
    {"astasmc", "gamma1", [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).astasmc.gamma1); }},
    {"astasmc", "epsilon", [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).astasmc.epsilon); }},
    {"astasmc", "leader_gain",
     [](Reader& r, const TomlValue& v) { return r.positive(v, &ctl(r).astasmc.leader_gain); }},
    // [conventional_dlmpc]: scheme (b)
    {"conventional_dlmpc", "lambda",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).conventional.lambda); }},
    {"conventional_dlmpc", "kp",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).conventional.kp); }},
    {"conventional_dlmpc", "kd",
     [](Reader& r, const TomlValue& v) { return r.vec5(v, Sign::kPositive, &ctl(r).conventional.kd); }},
    {"conventional_dlmpc", "observer",
     [](Reader& r, const TomlValue& v) {
       if (!r.string(v)) return false;
       if (!parse_observer_kind(v.string, &ctl(r).conventional.observer_kind)) {
         return r.fail("unknown observer \"%s\"; expected one of: %s", v.string, kObserverKindNames);
       }
       return true;
     }},
};

constexpr std::size_t kFieldCount = sizeof(kFields) / sizeof(kFields[0]);

struct ReadState {
  Reader reader;
  bool seen[kFieldCount] = {};
  unsigned seen_line[kFieldCount] = {};
};

bool table_known(const char* table) {
  for (const Field& f : kFields) {
    if (std::strcmp(f.table, table) == 0) return true;
  }
  return false;
}

bool on_table(void* context, const char* table, unsigned line, ConfigError* error) {
  const auto* s = static_cast<const ReadState*>(context);
  if (table_known(table)) return true;
  set_error(error, s->reader.file, line,
            "unknown table [%s]; expected one of: vehicle, can, realtime, timing, reference, "
            "path, formation, model, limits, gains, observer, mpc, astasmc, conventional_dlmpc",
            table);
  return false;
}

bool on_key(void* context, const char* table, const char* key, unsigned line,
            const TomlValue& value, ConfigError* error) {
  auto* s = static_cast<ReadState*>(context);
  Reader& r = s->reader;
  r.table = table;
  r.key = key;
  r.line = line;
  if (table[0] == '\0') {
    set_error(error, r.file, line, "key '%s' outside any table (expected it under a [table])", key);
    return false;
  }
  for (std::size_t i = 0; i < kFieldCount; ++i) {
    if (std::strcmp(kFields[i].table, table) != 0 || std::strcmp(kFields[i].key, key) != 0) {
      continue;
    }
    if (s->seen[i]) {
      return r.fail("given twice (first on line %u)", s->seen_line[i]);
    }
    s->seen[i] = true;
    s->seen_line[i] = line;
    if (std::strcmp(table, "reference") == 0 && r.reference_line == 0) r.reference_line = line;
    return kFields[i].apply(r, value);
  }
  // Unknown key: list the known ones of this table.
  char known[ConfigError::kMaxMessage / 2];
  std::size_t n = 0;
  known[0] = '\0';
  for (const Field& f : kFields) {
    if (std::strcmp(f.table, table) != 0) continue;
    const int w = std::snprintf(known + n, sizeof known - n, "%s%s", n ? ", " : "", f.key);
    if (w < 0 || static_cast<std::size_t>(w) >= sizeof known - n) break;
    n += static_cast<std::size_t>(w);
  }
  return r.fail("unknown key; expected one of: %s", known);
}

// Checks across fields, then the formation resolved into this vehicle's neighbours.
bool finish(Reader& r) {
  ControllerConfig& c = ctl(r);
  const unsigned number = r.cfg.vehicle_number;
  if (r.have_offsets != r.have_adjacency) {
    return r.have_offsets ? r.fail_at(r.offsets_line, "formation.adjacency",
                                      "missing (required with formation.offsets)")
                          : r.fail_at(r.adjacency_line, "formation.offsets",
                                      "missing (required with formation.adjacency)");
  }
  if (r.adjacency_rows != r.fleet) {
    return r.fail_at(r.adjacency_line, "formation.adjacency",
                     "expected %zu rows (one per vehicle in formation.offsets), got %zu", r.fleet,
                     r.adjacency_rows);
  }
  if (number > r.fleet) {
    return r.fail_at(r.number_line, "vehicle.number",
                     "expected a vehicle of the formation (1 to %zu), got %u", r.fleet, number);
  }
  FormationGraph g;
  g.vehicle_count = static_cast<std::uint8_t>(r.fleet);
  for (std::size_t i = 0; i < r.fleet; ++i) {
    for (int k = 0; k < 5; ++k) g.offset[i][k] = static_cast<real_t>(r.offsets[i][k]);
    for (std::size_t j = 0; j < r.fleet; ++j) {
      g.adjacency[i][j] = static_cast<real_t>(r.adjacency[i][j]);
    }
  }
  const auto index = static_cast<std::uint8_t>(number - 1);
  const Status ns = neighbours_of(g, index, &c.neighbours);
  if (ns == Status::kCapacity) {
    return r.fail_at(r.adjacency_line, "formation.adjacency",
                     "row %u: expected at most %zu neighbours (non-zero weights)", number - 1,
                     kMaxNeighbours);
  }
  if (ns != Status::kOk) {
    return r.fail_at(r.adjacency_line, "formation.adjacency", "row %u: invalid (%s)", number - 1,
                     to_string(ns));
  }
  c.vehicle_index = index;
  c.offset = g.offset[index];
  r.cfg.fleet_size = static_cast<std::uint8_t>(r.fleet);

  if (!(c.limits.z_min < c.limits.z_max)) {
    return r.fail_at(r.z_max_line, "limits.z_max", "expected z_max > z_min (%g), got %g",
                     static_cast<double>(c.limits.z_min), static_cast<double>(c.limits.z_max));
  }
  const double bound = 2.0 * static_cast<double>(c.observer.alpha1) *
                       static_cast<double>(c.observer.beta1) *
                       static_cast<double>(c.observer.beta2);
  if (!(static_cast<double>(c.observer.beta3) < bound)) {
    return r.fail_at(r.beta3_line, "observer.beta3",
                     "expected beta3 < 2 alpha1 beta1 beta2 = %g (Appendix A), got %g", bound,
                     static_cast<double>(c.observer.beta3));
  }
  if (c.control_period % c.nav_period != 0) {
    return r.fail_at(r.control_period_line, "timing.control_period",
                     "expected a whole multiple of timing.nav_period (%g s), got %g s",
                     static_cast<double>(c.nav_period) * 1e-6,
                     static_cast<double>(c.control_period) * 1e-6);
  }
  for (int k = 0; k < 5; ++k) {
    if (!(c.astasmc.alpha_min[k] <= c.astasmc.alpha_init[k] &&
          c.astasmc.alpha_init[k] <= c.astasmc.alpha_max[k])) {
      return r.fail_at(r.alpha_line, "astasmc.alpha_init",
                       "expected alpha_min <= alpha_init <= alpha_max in element %d", k);
    }
  }
  if (r.cfg.can.mode == can::FrameMode::kClassic && r.data_bitrate_set) {
    return r.fail_at(r.data_bitrate_line, "can.data_bitrate",
                     "only with can.mode = \"fd\" (classic CAN has one bit rate: can.bitrate)");
  }
  if (r.cfg.can.mode == can::FrameMode::kFd && r.cfg.can.data_bitrate < r.cfg.can.bitrate) {
    return r.fail_at(
        r.data_bitrate_line, "can.data_bitrate", "expected at least can.bitrate (%u), got %u",
        static_cast<unsigned>(r.cfg.can.bitrate), static_cast<unsigned>(r.cfg.can.data_bitrate));
  }
  r.cfg.app.frame_mode = r.cfg.can.mode;
  if (r.have_path) {
    if (r.reference_line != 0) {
      return r.fail_at(r.reference_line, "reference",
                       "give [reference] (the helix) or [path] (a route), not both ([path] on "
                       "line %u)",
                       r.path_line);
    }
    if (r.route.count == 0) return r.fail_at(r.path_line, "path.waypoints", "missing");
    if (!r.have_cruise) return r.fail_at(r.path_line, "path.cruise_speed", "missing");
    if (!r.have_start) r.route.law.start_speed = r.route.law.cruise_speed;
    const PathStatus ps = build_route(r.route, path_limits(c.limits), &c.reference);
    if (ps != PathStatus::kOk) {
      return r.fail_at(r.path_line, "path", "route refused (%s)", to_string(ps));
    }
  }
  // The controller checks the reference again at init: refuse here what it would refuse there
  // (a helix whose speed radius |angular_rate| leaves the speed range the helix supports).
  if (c.reference.kind == PathKind::kHelix &&
      validate(c.reference, path_limits(c.limits)) != PathStatus::kOk) {
    const HelixParams& h = c.reference.helix;
    return r.fail_at(r.rate_line != 0 ? r.rate_line : r.reference_line, "reference",
                     "expected a helix speed radius |angular_rate| in [%g, %g] m/s and "
                     "|climb_rate| <= %g m/s, got %g m/s and %g m/s",
                     static_cast<double>(kHelixMinHorizontalSpeed),
                     static_cast<double>(kHelixMaxSpeed), static_cast<double>(kHelixMaxSpeed),
                     static_cast<double>(h.radius * std::fabs(h.angular_rate)),
                     static_cast<double>(std::fabs(h.climb_rate)));
  }
  // The controller's own checks: each is covered by a field check above, so this only fails
  // if the two drift apart; it still keeps a bad configuration from starting.
  const Status vs = validate(c);
  if (vs != Status::kOk) {
    set_error(r.error, r.file, 0, "the controller refuses this configuration (%s)", to_string(vs));
    return false;
  }
  return true;
}

}  // namespace

VehicleConfig default_vehicle_config(std::uint8_t number) {
  VehicleConfig v;
  if (number < 1 || number > kPaperVehicleCount) number = 1;
  v.vehicle_number = number;
  v.fleet_size = kPaperVehicleCount;
  paper_controller_config(static_cast<std::uint8_t>(number - 1), &v.app.controller);
  v.app.frame_mode = v.can.mode;
  return v;
}

bool read_vehicle_config(const char* text, std::size_t size, const char* file, VehicleConfig* out,
                         ConfigError* error) {
  if (out == nullptr) {
    set_error(error, file, 0, "no configuration to fill");
    return false;
  }
  ReadState state;  // about 6 KB of stack: the formation as written, the seen flags
  Reader& r = state.reader;
  r.file = file;
  r.error = error;
  r.cfg = default_vehicle_config(1);
  r.cfg.app.perf_clock = out->app.perf_clock;
  for (std::uint8_t i = 0; i < kPaperVehicleCount; ++i) {
    ControllerConfig p;
    paper_controller_config(i, &p);
    for (int k = 0; k < 5; ++k) r.offsets[i][k] = static_cast<double>(p.offset[k]);
    // The paper's directed ring: vehicle i receives from vehicle i - 1.
    r.adjacency[i][(i + kPaperVehicleCount - 1) % kPaperVehicleCount] = 1.0;
  }
  if (!parse_toml(text, size, file, on_key, on_table, &state, error)) return false;
  if (!finish(r)) return false;
  *out = r.cfg;
  return true;
}

bool can_link_command(const CanSettings& can, char* buffer, std::size_t size) {
  const int n =
      can.mode == can::FrameMode::kFd
          ? std::snprintf(buffer, size, "ip link set %s up type can bitrate %u dbitrate %u fd on",
                          can.interface, static_cast<unsigned>(can.bitrate),
                          static_cast<unsigned>(can.data_bitrate))
          : std::snprintf(buffer, size, "ip link set %s up type can bitrate %u", can.interface,
                          static_cast<unsigned>(can.bitrate));
  return n > 0 && static_cast<std::size_t>(n) < size;
}

}  // namespace auv::config
