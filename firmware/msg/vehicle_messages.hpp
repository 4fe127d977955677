// Messages of the vehicle program besides the controller's own (messages.hpp): status and
// diagnostics, time sync, leader reference, mode and parameter commands. Plain data; their
// CAN layout is in firmware/protocol/catalogue.hpp.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/msg/messages.hpp"
#include "firmware/reference/helix.hpp"

namespace auv {

// Modes of the vehicle program (firmware/app/vehicle_app.hpp documents the transitions).
enum class VehicleMode : std::uint8_t {
  kIdle = 0,      // configured, commands zero force, waits for a run command
  kRun = 1,       // the configured scheme
  kFallback = 2,  // bounded backstepping laws (14) + (21): no neighbours or solver needed
  kSafe = 3,      // zero force (no navigation, or commanded)
};

constexpr const char* mode_name(VehicleMode m) {
  switch (m) {
    case VehicleMode::kIdle:
      return "idle";
    case VehicleMode::kRun:
      return "run";
    case VehicleMode::kFallback:
      return "fallback";
    case VehicleMode::kSafe:
      return "safe";
  }
  return "unknown";
}

struct StageTiming {
  std::uint32_t min_us = 0, max_us = 0, mean_us = 0;
};

struct ControllerStatusMsg {
  time_us stamp = 0;
  VehicleMode mode = VehicleMode::kIdle;
  std::uint8_t scheme = 0;
  std::uint8_t ctrl_status = 0;  // auv::Status of the last step
  std::uint8_t solver_status = 0;
  std::uint16_t iterations = 0;
  std::uint16_t deadline_misses = 0;  // saturating
  std::uint32_t frames_dropped = 0;   // every reason of the decoder summed
  std::uint32_t nav_rx = 0;
  std::uint32_t traj_rx = 0;
  StageTiming decode, control, publish;  // 4 us resolution on the bus, saturating at 262 ms
  // Bit k: the k-th in-neighbour (ascending vehicle index, NeighbourSet order) timed out by
  // receive time and is out of the cost; every neighbour's bit set: leader-only tracking.
  std::uint8_t neighbours_lost = 0;
};

struct TimeSync {
  time_us time = 0;
  std::uint32_t sequence = 0;
  std::uint8_t flags = 0;   // kTimeSyncStep: run the control step at `time` (lockstep)
  std::uint8_t source = 0;  // sending node, see kNodeMission / node_of_vehicle()
};
inline constexpr std::uint8_t kTimeSyncStep = 1;  // run the control step at `time`
inline constexpr std::uint8_t kTimeSyncEnd = 2;   // the run is over (lockstep drivers exit)

// Node numbers of the TimeSync source: the mission computer (or the simulator) is node 0, a
// vehicle acting as fleet master is node 1 + its index. A vehicle takes its clock, and the end
// of the run, only from the one node it is configured with (AppConfig::time_master).
inline constexpr std::uint8_t kNodeMission = 0;
constexpr std::uint8_t node_of_vehicle(std::uint8_t vehicle_index) {
  return static_cast<std::uint8_t>(vehicle_index + 1);
}

struct LeaderReference {
  HelixParams helix{};
};

struct ModeCommand {
  VehicleMode mode = VehicleMode::kIdle;  // kFallback cannot be commanded (it is automatic)
  std::uint8_t scheme = 255;              // Scheme value, 255 = keep the current scheme
};

enum class ParameterId : std::uint8_t {
  kNavTimeout = 1,        // s without a navigation sample before safe mode
  kNeighbourTimeout = 2,  // s without a neighbour's trajectory before fallback
  kRecoveryHold = 3,      // s of fresh inputs before leaving fallback/safe
};

struct ParameterCommand {
  ParameterId id = ParameterId::kNavTimeout;
  double value = 0;
};

// One part of a mission image upload (the image itself: firmware/mission/mission_image.hpp).
inline constexpr std::size_t kMissionUploadPartBytes = 44;
inline constexpr std::uint8_t kMissionTargetAll = 255;
struct MissionUploadPart {
  std::uint16_t mission_id = 0;
  std::uint8_t target = kMissionTargetAll;  // a vehicle index, or every vehicle
  std::uint8_t part = 0;                    // 0 .. parts - 1
  std::uint8_t parts = 1;
  std::uint8_t length = 0;  // bytes of data used (kMissionUploadPartBytes but in the last part)
  std::array<std::uint8_t, kMissionUploadPartBytes> data{};
};

enum class MissionState : std::uint8_t {
  kRefused = 0,  // the upload was refused: the last good mission stays in force
  kPending = 1,  // accepted, flown from its effective time on
  kActive = 2,   // accepted and being flown
};

struct MissionAck {
  std::uint16_t mission_id = 0;
  std::uint8_t version = 0;
  std::uint8_t reason = 0;  // MissionReason (0: accepted)
  std::uint8_t detail = 0;  // PathStatus or ScheduleStatus of a kPath / kSchedule refusal
  MissionState state = MissionState::kRefused;
};

}  // namespace auv
