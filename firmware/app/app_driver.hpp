// Glue between the vehicle program and any HAL bus backend (a template: the backend is
// chosen at compile time, no virtual dispatch).
#pragma once

#include <cstdint>

#include "firmware/app/vehicle_app.hpp"
#include "hal/can_bus.hpp"

namespace auv {

// Sends the outbox in order; every frame gets the same absolute deadline. Failed sends are
// counted by the app (a full TX queue past the deadline is a timeout, not a stall).
template <class Bus>
void flush_outbox(VehicleApp& app, Bus& bus, std::uint64_t deadline_us) {
  for (std::size_t k = 0; k < app.outbox_size(); ++k) {
    const hal::SendResult r = bus.send(app.outbox()[k], deadline_us);
    if (r == hal::SendResult::kTimeout) app.note_send_timeout();
    if (r == hal::SendResult::kError) app.note_send_error();
  }
  app.clear_outbox();
}

// Drains every frame the bus has now (deadline 0 = do not wait) into the app. Bounded by
// max_frames so one call cannot starve the periodic step.
template <class Bus>
std::size_t drain_bus(VehicleApp& app, Bus& bus, time_us now, std::size_t max_frames) {
  std::size_t n = 0;
  can::CanFrame f;
  while (n < max_frames && bus.receive(&f, 0) == hal::RecvResult::kFrame) {
    app.on_frame(f, now);
    ++n;
  }
  return n;
}

}  // namespace auv
