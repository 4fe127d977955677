// A mission as the mission computer uploads it: the route (waypoints, turn shape, time law,
// depth), the formation changes (every vehicle's new offset d_ir) and when it takes effect,
// serialised into one fixed-layout byte image with a CRC-16 over it, and checked by a vehicle
// against its own box before it may replace the mission it flies.
//
// Image (little-endian; reals as IEEE-754 binary64, so the values a vehicle decodes are the
// mission computer's bit for bit):
//   version u8 | mission_id u16 | effective_us u64 | fleet u8 | waypoints u8 | knots u8 |
//   changes u8 | turn_radius | ramp_length | cruise_speed | start_speed | ramp_time |
//   waypoints x (x, y) | knots x (s, z) | changes x (start, duration, fleet x d_ir[5]) |
//   CRC-16/CCITT-FALSE of everything before it (big-endian, as the transfer CRC).
// The counts are range-checked and the size must match them exactly: no count is trusted.
//
// Taking effect: a vehicle swaps an accepted mission in at its first control step at or after
// effective_us (0: at the next step, e.g. an upload before the run starts), so a fleet given
// the same mission switches at the same mission time. The path's time law runs on mission time
// as a configured path's does. Fixed size, no heap, every loop bounded by a compile-time maximum.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/control/controller_config.hpp"
#include "firmware/formation/offset_schedule.hpp"
#include "firmware/msg/messages.hpp"
#include "firmware/reference/path.hpp"

namespace auv {

inline constexpr std::uint8_t kMissionVersion = 1;

// Largest fleet a mission gives offsets for: the firmware's fleet maximum unless the build says
// less (the MCU image, toolchain/arm-none-eabi-cortex-m7.cmake: AUV_MAX_MISSION_FLEET, since the
// assembly buffer and the decoded mission grow by 80 bytes per vehicle and change).
#ifndef AUV_MAX_MISSION_FLEET
#define AUV_MAX_MISSION_FLEET 16
#endif
inline constexpr std::size_t kMaxMissionFleet =
    AUV_MAX_MISSION_FLEET < kMaxVehicles ? AUV_MAX_MISSION_FLEET : kMaxVehicles;

struct MissionChange {
  real_t start = R(0);                          // s, mission time the blend starts
  real_t duration = R(0);                       // s, the fleet's blend duration
  std::array<Vec5, kMaxMissionFleet> offset{};  // every vehicle's new d_ir
};

struct Mission {
  std::uint8_t version = kMissionVersion;
  std::uint16_t id = 0;
  time_us effective = 0;   // first step at or after it flies this mission (0: next step)
  std::uint8_t fleet = 0;  // vehicles the changes give offsets for
  RouteSpec route{};       // route.count >= 2
  std::uint8_t change_count = 0;
  std::array<MissionChange, kMaxFormationChanges> change{};
};

// Why a mission was refused (the MissionAck reason); kPath and kSchedule carry the PathStatus
// or ScheduleStatus of the check in MissionVerdict::detail.
enum class MissionReason : std::uint8_t {
  kOk = 0,
  kCrc,             // the image's CRC does not match its contents
  kUnknownVersion,  // a layout version this firmware does not read
  kMalformed,       // a count above its maximum, or a size that does not match the counts
  kFleet,           // the fleet does not cover this vehicle or one of its neighbours
  kPath,            // build_route() refused the route (detail: PathStatus)
  kSchedule,        // validate() refused the formation changes (detail: ScheduleStatus)
  kIncomplete,      // the upload's parts did not all arrive before another upload began
};

const char* to_string(MissionReason r);

struct MissionVerdict {
  MissionReason reason = MissionReason::kOk;
  std::uint8_t detail = 0;  // PathStatus or ScheduleStatus value, else 0
};

// Largest image: every count at its maximum.
inline constexpr std::size_t kMissionHeaderBytes = 1 + 2 + 8 + 4 + 5 * 8;
inline constexpr std::size_t kMissionMaxBytes =
    kMissionHeaderBytes + kMaxWaypoints * 16 + kMaxDepthKnots * 16 +
    kMaxFormationChanges * (16 + kMaxMissionFleet * 40) + 2;

// Size of the image of m (0 if a count is above its maximum).
std::size_t mission_image_size(const Mission& m);

// Writes the image of m into buf[0, cap) and returns its size, or 0 if a count is above its
// maximum or cap is too small. Non-finite values are written as they are (the vehicle refuses).
std::size_t encode_mission(const Mission& m, std::uint8_t* buf, std::size_t cap);

// Reads an image: kCrc, kUnknownVersion or kMalformed, else kOk with *out filled. Reads only
// buf[0, n). On a refusal *out is unspecified.
MissionVerdict decode_mission(const std::uint8_t* buf, std::size_t n, Mission* out);

// Checks a decoded mission for the vehicle `c` configures (its index, neighbours, offset and
// limits): the route compiled against path_limits(c.limits), the changes turned into this
// vehicle's offset schedule (its own new d_ir and its neighbours' relative offsets) and
// validated against offset_bounds(c.limits). *path and *schedule are written only on kOk.
MissionVerdict check_mission(const Mission& m, const ControllerConfig& c, ReferencePath* path,
                             OffsetSchedule* schedule);

}  // namespace auv
