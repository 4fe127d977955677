// The error of a configuration read: which file, which line, and a sentence saying which field
// and what was expected. Fixed-size storage, so a reader can fail without allocating.
#pragma once

#include <cstddef>

namespace auv::config {

struct ConfigError {
  static constexpr std::size_t kMaxMessage = 384;
  unsigned line = 0;          // 1-based line of the offending text (0: the file as a whole)
  char message[kMaxMessage];  // "FILE:LINE: field 'table.key': expected ..., got ..."

  ConfigError() { message[0] = '\0'; }
};

// Formats into e->message (printf-style, truncated to fit). "FILE:LINE: " or "FILE: " first.
void set_error(ConfigError* e, const char* file, unsigned line, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));

}  // namespace auv::config
