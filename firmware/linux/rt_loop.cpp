#include "firmware/linux/rt_loop.hpp"

#include <errno.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>

namespace auv::rt {

std::uint64_t PeriodicSchedule::complete(std::uint64_t now) {
  ++stats_.steps;
  const std::uint64_t following = next_ + period_;
  if (now <= following) {
    next_ = following;
    return 0;
  }
  // Late: the first boundary of the grid start + k period strictly after `now`.
  const std::uint64_t k = (now - start_) / period_ + 1;
  const std::uint64_t boundary = start_ + k * period_;
  const std::uint64_t skipped = (boundary - following) / period_;
  ++stats_.overruns;
  stats_.missed_periods += skipped;
  if (now - following > stats_.max_lateness_ns) stats_.max_lateness_ns = now - following;
  next_ = boundary;
  return skipped;
}

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

bool sleep_until_ns(std::uint64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000ull);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000ull);
  for (;;) {
    const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (rc == 0) return true;
    if (rc == EINTR) return false;
    // EINVAL etc. cannot happen with a valid deadline; do not spin on it.
    return true;
  }
}

bool apply_realtime(const RtSettings& s, char* msg, std::size_t size) {
  if (size > 0) msg[0] = '\0';
  if (s.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int e = errno;
    std::snprintf(msg, size,
                  "realtime.lock_memory: mlockall failed: %s (needs CAP_IPC_LOCK or a large "
                  "enough RLIMIT_MEMLOCK: LimitMEMLOCK=infinity in the unit)",
                  strerror(e));
    return false;
  }
  if (s.cpu >= 0) {
    const long cpus = sysconf(_SC_NPROCESSORS_CONF);
    if (s.cpu >= CPU_SETSIZE || (cpus > 0 && s.cpu >= cpus)) {
      std::snprintf(msg, size,
                    "realtime.cpu: CPU %d does not exist (this machine has CPUs 0 to %ld)", s.cpu,
                    cpus - 1);
      return false;
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(s.cpu), &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      const int e = errno;
      std::snprintf(msg, size, "realtime.cpu: cannot pin to CPU %d: %s%s", s.cpu, strerror(e),
                    e == EINVAL ? " (not in this process's allowed CPUs: see taskset -p, "
                                  "CPUAffinity= in the unit)"
                                : "");
      return false;
    }
  }
  if (s.priority > 0) {
    const int lo = sched_get_priority_min(SCHED_FIFO);
    const int hi = sched_get_priority_max(SCHED_FIFO);
    if (s.priority < lo || s.priority > hi) {
      std::snprintf(msg, size, "realtime.priority: %d is outside SCHED_FIFO's %d to %d", s.priority,
                    lo, hi);
      return false;
    }
    sched_param p{};
    p.sched_priority = s.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
      const int e = errno;
      std::snprintf(msg, size,
                    "realtime.priority: SCHED_FIFO priority %d refused: %s (needs CAP_SYS_NICE "
                    "or RLIMIT_RTPRIO >= %d: LimitRTPRIO= in the unit; set priority = 0 for "
                    "normal scheduling)",
                    s.priority, strerror(e), s.priority);
      return false;
    }
  }
  return true;
}

}  // namespace auv::rt
