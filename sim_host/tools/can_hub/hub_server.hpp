// The server of the userspace CAN bus (the clients are hal/linux/hub_bus.hpp): listens on the
// bus's abstract UNIX address, relays every frame a client sends to every other client in the
// order it received them (one total order, like a CAN bus), never back to the sender. Keeps a
// FIFO per client and never blocks on a slow one. A simulator tool, not part of the HAL.
#pragma once

#include <string>

namespace auv::tools {

// Runs until *stop becomes true or, with exit_when_empty, until every client that connected
// has gone. Returns 0, or 1 with a message on stderr if it cannot listen.
int run_hub(const std::string& name, const volatile bool* stop, bool exit_when_empty);

}  // namespace auv::tools
