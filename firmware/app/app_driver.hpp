// Glue between the vehicle program and any HAL bus backend (a template: the backend is
// chosen at compile time, no virtual dispatch).
#pragma once

#include <cstdint>

#include "firmware/app/vehicle_app.hpp"
#include "hal/bus_contract.hpp"

namespace auv {

// Sends the outbox in order; every frame gets the same absolute deadline. Failed sends are
// counted by the app (a full TX queue past the deadline is a timeout, not a stall).
template <class Bus>
void flush_outbox(VehicleApp& app, Bus& bus, std::uint64_t deadline_us) {
  static_assert(hal::is_can_bus_v<Bus>, "flush_outbox needs a HAL CAN bus (hal/bus_contract.hpp)");
  for (std::size_t k = 0; k < app.outbox_size(); ++k) {
    const hal::SendResult r = bus.send(app.outbox()[k], deadline_us);
    if (r == hal::SendResult::kTimeout) app.note_send_timeout();
    if (r == hal::SendResult::kError) app.note_send_error();
  }
  app.clear_outbox();
}

}  // namespace auv
