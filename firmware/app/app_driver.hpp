// Glue between the vehicle program and any HAL bus backend (a template: the backend is
// chosen at compile time, no virtual dispatch).
#pragma once

#include <cstdint>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/protocol/catalogue.hpp"
#include "hal/bus_contract.hpp"

namespace auv {

// The bus acceptance filters of a vehicle: a superset of what its decoder listens to, so that
// the receive queue holds only frames the vehicle uses (on a shared bus the others' navigation,
// commands and status are most of the traffic, and a queue that overflows loses frames of
// multi-frame transfers). Four filters, each an id and a mask:
//   TimeSync 0x010, LeaderReference 0x018 and MissionUpload 0x01C (and the unused 0x014); the
//   vehicle's ModeCommand and ParameterCommand; its NavPose and NavVelocity; every Trajectory
//   (the decoder keeps the neighbours').
inline constexpr std::size_t kAcceptanceFilters = 4;
inline void acceptance_filters(const VehicleApp& app, hal::CanFilter (&out)[kAcceptanceFilters]) {
  using can::MessageKind;
  const std::uint8_t v = app.config().controller.vehicle_index;
  const std::uint16_t sync = can::can_id(MessageKind::kTimeSync, 0);
  const std::uint16_t leader = can::can_id(MessageKind::kLeaderReference, 0);
  const std::uint16_t mode = can::can_id(MessageKind::kModeCommand, v);
  const std::uint16_t param = can::can_id(MessageKind::kParameterCommand, v);
  const std::uint16_t pose = can::can_id(MessageKind::kNavPose, v);
  const std::uint16_t vel = can::can_id(MessageKind::kNavVelocity, v);
  // A pair of ids differing in one bit passes one filter whose mask leaves that bit out.
  auto pair = [](std::uint16_t a, std::uint16_t b) {
    return hal::CanFilter{a, static_cast<std::uint32_t>(0x7FFu & ~static_cast<unsigned>(a ^ b))};
  };
  const std::uint16_t upload = can::can_id(MessageKind::kMissionUpload, 0);
  out[0] =
      hal::CanFilter{sync, static_cast<std::uint32_t>(
                               0x7FFu & ~static_cast<unsigned>((sync ^ leader) | (sync ^ upload)))};
  out[1] = pair(mode, param);
  out[2] = pair(pose, vel);
  out[3] = hal::CanFilter{can::can_id(MessageKind::kTrajectory, 0),
                          0x7FFu & ~static_cast<std::uint32_t>(can::kVehicleIdMask)};
}
constexpr bool one_bit_apart(can::MessageKind a, can::MessageKind b) {
  const unsigned x = can::message_def(a).base_id ^ can::message_def(b).base_id;
  const bool per_vehicle = can::message_def(a).per_vehicle;
  return x != 0 && (x & (x - 1)) == 0 && (!per_vehicle || (x & can::kVehicleIdMask) == 0) &&
         per_vehicle == can::message_def(b).per_vehicle;
}
// Filter 0 leaves out the two bits in which the upload differs from the time sync and the
// leader reference: 0x010, 0x014, 0x018, 0x01C pass.
static_assert((can::message_def(can::MessageKind::kTimeSync).base_id ^
               can::message_def(can::MessageKind::kMissionUpload).base_id) == 0x00C,
              "filter 0 passes the mission upload beside the time sync and leader reference");
static_assert(one_bit_apart(can::MessageKind::kTimeSync, can::MessageKind::kLeaderReference) &&
                  one_bit_apart(can::MessageKind::kModeCommand,
                                can::MessageKind::kParameterCommand) &&
                  one_bit_apart(can::MessageKind::kNavPose, can::MessageKind::kNavVelocity),
              "acceptance_filters pairs ids that differ in one bit (outside a per-vehicle id's "
              "vehicle field)");

template <class Bus>
bool install_acceptance_filters(const VehicleApp& app, Bus& bus) {
  hal::CanFilter f[kAcceptanceFilters];
  acceptance_filters(app, f);
  return bus.set_filters(f, kAcceptanceFilters);
}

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
