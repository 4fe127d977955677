#include "firmware/linux/stop_signal.hpp"

#include <signal.h>
#include <string.h>

#include <cerrno>
#include <cstdio>

namespace auv::rt {
namespace {

// Written by the handler only: plain ints are as atomic as sig_atomic_t on every Linux target.
volatile int g_stop = 0;
volatile sig_atomic_t g_signal = 0;

void on_stop(int sig) {
  g_signal = sig;
  g_stop = 1;
}

}  // namespace

bool install_stop_handlers(char* msg, std::size_t size) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR
  const int signals[] = {SIGTERM, SIGINT};
  for (int sig : signals) {
    if (sigaction(sig, &sa, nullptr) != 0) {
      const int e = errno;
      std::snprintf(msg, size, "sigaction(%s): %s", sig == SIGTERM ? "SIGTERM" : "SIGINT",
                    strerror(e));
      return false;
    }
  }
  return true;
}

const volatile int* stop_flag() {
  return &g_stop;
}

bool stop_requested() {
  return g_stop != 0;
}

int stop_signal() {
  return static_cast<int>(g_signal);
}

}  // namespace auv::rt
