// Feeds a ReplayCanBus into the one lockstep driver of the vehicle program
// (firmware/app/lockstep_driver.hpp, the same LockstepDriver the Linux vehicle and the CAN SIL
// use): at every recorded instant each received frame goes to LockstepDriver::on_frame, which
// decodes it at the lockstep time and, for a TimeSync with the step flag, steps the app and
// sends its outbox. Shared by the Cortex-M7 image and the host recorder's self-check so both
// drive the app the same way.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/app/lockstep_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "hal/baremetal/replay_bus.hpp"

namespace auv::baremetal {

// Hook: void at_instant(std::uint64_t t) (before the instant's frames);
//       void before_frame(std::size_t k) (before each frame; k = the step it would run);
//       void after_step(std::size_t k, const VehicleApp&) (after a frame that ran step k).
// Returns the number of steps run.
template <class Hook>
std::size_t run_replay(LockstepDriver<hal::ReplayCanBus>& driver, hal::ReplayCanBus& bus,
                       Hook& hook) {
  std::size_t steps = 0;
  std::uint64_t instant = 0;
  while (bus.next_instant(&instant)) {
    hook.at_instant(instant);
    can::CanFrame f;
    // Bounded by the frames of this instant in the (finite) table.
    while (bus.receive(&f, 0) == hal::RecvResult::kFrame) {
      hook.before_frame(steps);
      if (!driver.on_frame(f, 0)) continue;
      hook.after_step(steps, driver.app());
      ++steps;
    }
  }
  return steps;
}

}  // namespace auv::baremetal
