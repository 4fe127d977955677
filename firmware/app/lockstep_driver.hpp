// The one lockstep driver of a VehicleApp, over any HAL bus (a template: the backend is fixed
// at compile time). The vehicle program (firmware/linux/auv_fw --lockstep and --replay) and
// the in-process CAN SIL both hand every received frame to on_frame(); when the frame is the
// simulator's TimeSync with the step flag, the driver moves its lockstep clock to the step
// time, steps the app and sends the outbox. Time moves only when the simulator says so, which
// makes a multi-process run deterministic.
#pragma once

#include <cstdint>

#include "firmware/app/app_driver.hpp"
#include "firmware/app/vehicle_app.hpp"
#include "hal/bus_contract.hpp"
#include "hal/clock.hpp"

namespace auv {

template <class Bus>
class LockstepDriver {
  static_assert(hal::is_can_bus_v<Bus>,
                "LockstepDriver needs a HAL CAN bus (hal/bus_contract.hpp)");
  static_assert(hal::is_clock_v<hal::LockstepClock>, "LockstepClock must meet the clock contract");

 public:
  // Sees every frame the app sends, with its step time, before it goes to the bus (e.g. to
  // write a log); may be null.
  using Tap = void (*)(void* ctx, const can::CanFrame& f, time_us t);

  // Installs the vehicle's acceptance filters on the bus (app_driver.hpp): the receive queue
  // then holds only the frames the vehicle uses.
  LockstepDriver(VehicleApp& app, Bus& bus) : app_(app), bus_(bus) {
    filters_ok_ = install_acceptance_filters(app_, bus_);
  }
  // False if the bus refused the filters (the vehicle then receives everything).
  bool filters_installed() const { return filters_ok_; }

  void set_tap(Tap tap, void* ctx) {
    tap_ = tap;
    tap_ctx_ = ctx;
  }

  // Hands one received frame to the app at the lockstep time. If it requested a step: steps
  // at the requested time and sends the outbox (each send waits at most until
  // send_deadline_us on the bus's clock). Returns true if a step ran.
  bool on_frame(const can::CanFrame& f, std::uint64_t send_deadline_us) {
    app_.on_frame(f, clock_.now_us());
    time_us t = 0;
    if (!app_.take_step_request(&t)) {
      if (app_.outbox_size() > 0) send_outbox(clock_.now_us(), send_deadline_us);  // answers
      return false;
    }
    clock_.advance_to(t);
    app_.step(t);
    send_outbox(t, send_deadline_us);
    return true;
  }

  std::uint64_t now_us() const { return clock_.now_us(); }
  VehicleApp& app() { return app_; }

 private:
  void send_outbox(time_us t, std::uint64_t send_deadline_us) {
    if (tap_ != nullptr) {
      for (std::size_t k = 0; k < app_.outbox_size(); ++k) tap_(tap_ctx_, app_.outbox()[k], t);
    }
    flush_outbox(app_, bus_, send_deadline_us);
  }

  VehicleApp& app_;
  Bus& bus_;
  hal::LockstepClock clock_;
  bool filters_ok_ = false;
  Tap tap_ = nullptr;
  void* tap_ctx_ = nullptr;
};

}  // namespace auv
