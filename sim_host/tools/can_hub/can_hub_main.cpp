// auv_canhub: the userspace CAN bus for hosts whose kernel has no CAN (server side; clients:
// hal/linux/hub_bus.hpp).
//   auv_canhub NAME [--exit-when-empty]
// Clients (auv_fw --bus hub:NAME, auv_can_sil --bus hub:NAME) connect to it; it relays every
// frame to every other client in one total order. SIGINT/SIGTERM stop it.
#include <signal.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "sim_host/tools/can_hub/hub_server.hpp"

namespace {
volatile bool g_stop = false;
void on_signal(int) {
  g_stop = true;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0) {
    std::fprintf(stderr, "usage: auv_canhub NAME [--exit-when-empty]\n");
    return 2;
  }
  const bool exit_when_empty = argc > 2 && std::strcmp(argv[2], "--exit-when-empty") == 0;
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);
  return auv::tools::run_hub(argv[1], &g_stop, exit_when_empty);
}
