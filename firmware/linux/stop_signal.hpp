// SIGTERM / SIGINT -> a flag the vehicle loop polls, so that it sends a safe zero command and
// exits cleanly instead of dying mid-step (systemd stops a service with SIGTERM).
//
// The handlers are installed without SA_RESTART, so a blocking receive or clock_nanosleep
// returns EINTR at once and the loop sees the flag within one call.
#pragma once

#include <csignal>
#include <cstddef>

namespace auv::rt {

// Installs the handlers. Returns false (with the reason in msg) if sigaction fails.
bool install_stop_handlers(char* msg, std::size_t size);

// Non-zero once SIGTERM or SIGINT arrived (the loop's stop flag; int for run_periodic).
const volatile int* stop_flag();
bool stop_requested();
// The signal that asked to stop (0: none yet).
int stop_signal();

}  // namespace auv::rt
