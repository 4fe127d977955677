// Drives a VehicleApp from a ReplayCanBus exactly as the in-process CAN SIL drives its
// vehicles (sim_host/can_sil/can_sil_runner.cpp): at every instant the received frames go to
// on_frame() with the vehicle's clock (the time of its last step); a TimeSync with the step
// flag runs step() at once and the outbox goes out before the next frame is read. Shared by
// the Cortex-M7 image and the host recorder's self-check so both drive the app the same way.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/app/app_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "hal/baremetal/replay_bus.hpp"

namespace auv::baremetal {

// Hook: void at_instant(std::uint64_t t) (before the instant's frames);
//       void before_step(std::size_t k); void after_step(std::size_t k, const VehicleApp&).
// Returns the number of steps run.
template <class Hook>
std::size_t run_replay(VehicleApp& app, hal::ReplayCanBus& bus, Hook& hook) {
  std::size_t steps = 0;
  time_us clock = 0;  // the vehicle's clock: advanced to each step's time (lockstep)
  std::uint64_t instant = 0;
  while (bus.next_instant(&instant)) {
    hook.at_instant(instant);
    can::CanFrame f;
    // Bounded by the frames of this instant in the (finite) table.
    while (bus.receive(&f, 0) == hal::RecvResult::kFrame) {
      app.on_frame(f, clock);
      time_us t = 0;
      if (!app.take_step_request(&t)) continue;
      if (t > clock) clock = t;
      hook.before_step(steps);
      app.step(t);
      hook.after_step(steps, app);
      flush_outbox(app, bus, 0);
      ++steps;
    }
  }
  return steps;
}

}  // namespace auv::baremetal
