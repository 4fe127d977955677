#include "firmware/config/config_error.hpp"

#include <cstdarg>
#include <cstdio>

namespace auv::config {

void set_error(ConfigError* e, const char* file, unsigned line, const char* fmt, ...) {
  if (e == nullptr) return;
  e->line = line;
  int n = line > 0 ? std::snprintf(e->message, ConfigError::kMaxMessage, "%s:%u: ", file, line)
                   : std::snprintf(e->message, ConfigError::kMaxMessage, "%s: ", file);
  if (n < 0) n = 0;
  const auto used = static_cast<std::size_t>(n);
  if (used >= ConfigError::kMaxMessage) return;
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(e->message + used, ConfigError::kMaxMessage - used, fmt, args);
  va_end(args);
}

}  // namespace auv::config
