#include "firmware/linux/config_file.hpp"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

namespace auv::config {

bool load_vehicle_config(const char* path, VehicleConfig* out, ConfigError* error) {
  static char text[kMaxConfigFileBytes + 1];
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    set_error(error, path, 0, "cannot open: %s", strerror(errno));
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) == 0 && !S_ISREG(st.st_mode)) {
    ::close(fd);
    set_error(error, path, 0, "not a regular file");
    return false;
  }
  std::size_t size = 0;
  for (;;) {
    const ssize_t n = ::read(fd, text + size, sizeof text - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      ::close(fd);
      set_error(error, path, 0, "cannot read: %s", strerror(e));
      return false;
    }
    if (n == 0) break;
    size += static_cast<std::size_t>(n);
    if (size > kMaxConfigFileBytes) {
      ::close(fd);
      set_error(error, path, 0, "larger than %zu bytes (not a vehicle configuration)",
                kMaxConfigFileBytes);
      return false;
    }
  }
  ::close(fd);
  return read_vehicle_config(text, size, path, out, error);
}

}  // namespace auv::config
