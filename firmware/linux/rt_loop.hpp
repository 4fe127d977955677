// The real-time pieces of the Linux vehicle loop: scheduling of the calling thread (SCHED_FIFO
// priority, CPU affinity, locked memory) and a periodic schedule on absolute deadlines.
//
// Deadlines are absolute on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME): the k-th step is
// due at start + k h, whatever the previous steps took, so jitter never accumulates.
//
// Overrun policy: a step that finishes after the start of the next period is late. The loop
// does not run the missed steps back to back (a burst would send stale commands and be late
// again); it skips to the first period boundary after the late step's end, on the original
// grid, counts one overrun and the periods skipped, and the caller tells the application
// (VehicleApp::note_deadline_miss) so that the count goes out in the status message.
#pragma once

#include <cstddef>
#include <cstdint>

namespace auv::rt {

struct RtSettings {
  int priority = 0;          // SCHED_FIFO 1..99; 0: leave the thread's policy alone
  int cpu = -1;              // pin to this CPU; -1: leave the affinity alone
  bool lock_memory = false;  // mlockall(MCL_CURRENT | MCL_FUTURE)
};

// Applies `s` to the calling thread (memory first, then affinity, then priority). On failure
// returns false with a sentence in msg saying which setting, why, and what grants it; nothing
// is rolled back (the caller exits).
bool apply_realtime(const RtSettings& s, char* msg, std::size_t size);

// Monotonic time in nanoseconds, and a sleep until an absolute monotonic deadline. Returns
// false if a signal interrupted the sleep (the caller then checks its stop flag).
std::uint64_t monotonic_ns();
bool sleep_until_ns(std::uint64_t deadline_ns);

// The clock the loop runs on: the real one, or a test's.
struct MonotonicClockNs {
  std::uint64_t now() const { return monotonic_ns(); }
  bool sleep_until(std::uint64_t t) const { return sleep_until_ns(t); }
};

struct LoopStats {
  std::uint64_t steps = 0;
  std::uint64_t overruns = 0;         // late steps
  std::uint64_t missed_periods = 0;   // period boundaries skipped because of them
  std::uint64_t max_lateness_ns = 0;  // largest (end of step - next deadline) of a late step
};

// The deadline arithmetic, without any clock: what comes after a step that ended at `now`.
class PeriodicSchedule {
 public:
  PeriodicSchedule(std::uint64_t start_ns, std::uint64_t period_ns)
      : start_(start_ns), period_(period_ns > 0 ? period_ns : 1), next_(start_ns) {}

  // The deadline of the step to run now.
  std::uint64_t deadline() const { return next_; }

  // The step due at deadline() ended at `now`: advances to the next deadline, applying the
  // overrun policy. Returns the number of periods skipped (0: on time).
  std::uint64_t complete(std::uint64_t now);

  const LoopStats& stats() const { return stats_; }

 private:
  std::uint64_t start_;
  std::uint64_t period_;
  std::uint64_t next_;
  LoopStats stats_{};
};

// Runs step(deadline) at every deadline until *stop becomes non-zero or step returns false;
// after each step calls on_late(skipped) for a late one and idle() once per period (the
// watchdog kick). Step: bool(std::uint64_t), OnLate: void(std::uint64_t), Idle: void().
template <class Clock, class Step, class OnLate, class Idle>
LoopStats run_periodic(const Clock& clock, std::uint64_t period_ns, const volatile int* stop,
                       Step&& step, OnLate&& on_late, Idle&& idle) {
  PeriodicSchedule schedule(clock.now() + period_ns, period_ns);
  while (*stop == 0) {
    if (!clock.sleep_until(schedule.deadline())) continue;  // interrupted: re-check the flag
    if (*stop != 0) break;
    if (!step(schedule.deadline())) break;
    const std::uint64_t skipped = schedule.complete(clock.now());
    if (skipped > 0) on_late(skipped);
    idle();
  }
  return schedule.stats();
}

}  // namespace auv::rt
