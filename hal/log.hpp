// Logging interface of the HAL: a backend provides `void write(LogLevel, const char* line)`.
// log_printf formats into a fixed stack buffer (no heap) and hands the line to the backend.
#pragma once

#include <cstdarg>
#include <cstdio>

namespace auv::hal {

enum class LogLevel : unsigned char { kDebug, kInfo, kWarning, kError };

constexpr const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "?";
}

// Discards everything (bare metal without a console, tests).
struct NullLog {
  void write(LogLevel, const char*) {}
};

template <class Log>
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
void log_printf(Log& log, LogLevel level, const char* fmt, ...) {
  char line[160];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  log.write(level, line);
}

}  // namespace auv::hal
