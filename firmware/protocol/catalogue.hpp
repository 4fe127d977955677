// The message catalogue: the single source of every CAN message of the formation firmware.
//
// Each entry gives the CAN identifier, the name, and every signal with its bit layout
// (little-endian / Intel, bit 0 = LSB of payload byte 0), encoding, scale, offset, unit and
// valid physical range. The typed pack/unpack code (codec.hpp) and docs/auv_formation.dbc
// (written by sim_host/tools/dbc from this table, checked by tests/unit/test_protocol.cpp) both
// come from here, so the C++ code and the DBC cannot drift apart.
//
// physical = raw * scale + offset for integer signals; float64 signals carry IEEE-754 binary64
// bits unchanged (scale 1, offset 0), so navigation, force and trajectory values cross the bus
// exactly and a lockstep run over CAN equals the in-process run bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/core/config.hpp"

namespace auv::can {

enum class SignalType : std::uint8_t { kUnsigned, kSigned, kFloat64 };

struct SignalDef {
  const char* name;
  std::uint16_t start_bit;  // within the message payload (group signals: within one group)
  std::uint8_t bits;        // 1..64 (float64: 64)
  SignalType type;
  double scale;
  double offset;
  double min;  // valid physical range, inclusive; values outside are rejected on both sides
  double max;
  const char* unit;
};

enum class MessageKind : std::uint8_t {
  kTimeSync = 0,
  kLeaderReference,
  kModeCommand,
  kParameterCommand,
  kNavPose,
  kNavVelocity,
  kForceCommand,
  kControllerStatus,
  kTrajectory,
  kMissionUpload,
  kMissionAck,
  kCount
};

struct MessageDef {
  MessageKind kind;
  const char* name;
  std::uint16_t base_id;  // 11-bit CAN id; per-vehicle messages add the vehicle index (0..15)
  bool per_vehicle;
  const SignalDef* signals;  // fixed part
  std::uint8_t signal_count;
  std::uint16_t fixed_bytes;  // payload bytes of the fixed part
  // Optional repeated group (trajectory samples): group_max copies of group_bytes each,
  // following the fixed part; the count actually present is the signal named by count_signal.
  const SignalDef* group;
  std::uint8_t group_count;
  std::uint16_t group_bytes;
  std::uint8_t group_max;
  std::uint8_t count_signal;  // index into signals of the repeat count (if group != nullptr)
  const char* comment;
};

inline constexpr std::uint16_t kVehicleIdMask = 0x00F;  // low 4 id bits: vehicle index
inline constexpr std::size_t kIdVehicles = 16;
static_assert(kMaxVehicles <= kIdVehicles, "vehicle index must fit the id's vehicle field");

inline constexpr double kMaxStampUs = 9007199254740992.0;  // 2^53 us: exact in a double
inline constexpr double kPosMax = 1e5;                     // m
inline constexpr double kAngleMax = 64.0;                  // rad (predictions may wind up)
inline constexpr double kLinVelMax = 50.0;                 // m/s
inline constexpr double kAngVelMax = 20.0;                 // rad/s
inline constexpr double kForceMax = 1e5;                   // N, N m

// --- signal tables -------------------------------------------------------------------------
inline constexpr SignalDef kTimeSyncSignals[] = {
    {"time_us", 0, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"sequence", 64, 32, SignalType::kUnsigned, 1, 0, 0, 4294967295.0, ""},
    {"flags", 96, 8, SignalType::kUnsigned, 1, 0, 0, 3, ""},  // bit 0 step now, bit 1 end of run
    // Sending node: 0 = mission computer / simulator, 1 + v = vehicle v acting as fleet master.
    {"source", 104, 8, SignalType::kUnsigned, 1, 0, 0, kMaxVehicles, ""},
};

inline constexpr SignalDef kLeaderReferenceSignals[] = {
    {"radius", 0, 64, SignalType::kFloat64, 1, 0, 0, 1e4, "m"},
    {"angular_rate", 64, 64, SignalType::kFloat64, 1, 0, -10, 10, "rad/s"},
    {"climb_rate", 128, 64, SignalType::kFloat64, 1, 0, -10, 10, "m/s"},
    {"x_centre", 192, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"y_centre", 256, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"z0", 320, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
};

inline constexpr SignalDef kModeCommandSignals[] = {
    {"mode", 0, 8, SignalType::kUnsigned, 1, 0, 0, 3, ""},      // VehicleMode
    {"scheme", 8, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},  // Scheme, 255 = keep
};

inline constexpr SignalDef kParameterCommandSignals[] = {
    {"param_id", 0, 8, SignalType::kUnsigned, 1, 0, 1, 3, ""},  // ParameterId
    {"value", 64, 64, SignalType::kFloat64, 1, 0, -1e9, 1e9, ""},
};

inline constexpr SignalDef kNavPoseSignals[] = {
    {"stamp_us", 0, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"x", 64, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"y", 128, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"z", 192, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"theta", 256, 64, SignalType::kFloat64, 1, 0, -kAngleMax, kAngleMax, "rad"},
    {"psi", 320, 64, SignalType::kFloat64, 1, 0, -kAngleMax, kAngleMax, "rad"},
};

inline constexpr SignalDef kNavVelocitySignals[] = {
    {"stamp_us", 0, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"u", 64, 64, SignalType::kFloat64, 1, 0, -kLinVelMax, kLinVelMax, "m/s"},
    {"v", 128, 64, SignalType::kFloat64, 1, 0, -kLinVelMax, kLinVelMax, "m/s"},
    {"w", 192, 64, SignalType::kFloat64, 1, 0, -kLinVelMax, kLinVelMax, "m/s"},
    {"q", 256, 64, SignalType::kFloat64, 1, 0, -kAngVelMax, kAngVelMax, "rad/s"},
    {"r", 320, 64, SignalType::kFloat64, 1, 0, -kAngVelMax, kAngVelMax, "rad/s"},
};

inline constexpr SignalDef kForceCommandSignals[] = {
    {"stamp_us", 0, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"X", 64, 64, SignalType::kFloat64, 1, 0, -kForceMax, kForceMax, "N"},
    {"Y", 128, 64, SignalType::kFloat64, 1, 0, -kForceMax, kForceMax, "N"},
    {"Z", 192, 64, SignalType::kFloat64, 1, 0, -kForceMax, kForceMax, "N"},
    {"M", 256, 64, SignalType::kFloat64, 1, 0, -kForceMax, kForceMax, "N.m"},
    {"N", 320, 64, SignalType::kFloat64, 1, 0, -kForceMax, kForceMax, "N.m"},
};

// Stage timings: raw unit 4 us, so 16 bits cover 0..262 ms (> the 100 ms control period).
inline constexpr double kStageLsbUs = 4.0;
inline constexpr double kStageMaxUs = 65535.0 * kStageLsbUs;
inline constexpr SignalDef kControllerStatusSignals[] = {
    {"stamp_us", 0, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"mode", 64, 8, SignalType::kUnsigned, 1, 0, 0, 3, ""},
    {"scheme", 72, 8, SignalType::kUnsigned, 1, 0, 0, 3, ""},
    {"ctrl_status", 80, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"solver_status", 88, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"iterations", 96, 16, SignalType::kUnsigned, 1, 0, 0, 65535, ""},
    {"deadline_misses", 112, 16, SignalType::kUnsigned, 1, 0, 0, 65535, ""},
    {"frames_dropped", 128, 32, SignalType::kUnsigned, 1, 0, 0, 4294967295.0, ""},
    {"nav_rx", 160, 32, SignalType::kUnsigned, 1, 0, 0, 4294967295.0, ""},
    {"traj_rx", 192, 32, SignalType::kUnsigned, 1, 0, 0, 4294967295.0, ""},
    {"decode_min", 224, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"decode_max", 240, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"decode_mean", 256, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"control_min", 272, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"control_max", 288, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"control_mean", 304, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"publish_min", 320, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"publish_max", 336, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"publish_mean", 352, 16, SignalType::kUnsigned, kStageLsbUs, 0, 0, kStageMaxUs, "us"},
    {"neighbours_lost", 368, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
};

inline constexpr SignalDef kTrajectorySignals[] = {
    {"sender", 0, 8, SignalType::kUnsigned, 1, 0, 0, kMaxVehicles - 1, ""},
    {"length", 8, 8, SignalType::kUnsigned, 1, 0, 1, kMaxHorizon + 1, ""},
    {"stamp_us", 16, 64, SignalType::kUnsigned, 1, 0, 0, kMaxStampUs, "us"},
    {"period_us", 80, 32, SignalType::kUnsigned, 1, 0, 1, 1e7, "us"},
};
inline constexpr SignalDef kTrajectorySampleSignals[] = {
    {"x", 0, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"y", 64, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"z", 128, 64, SignalType::kFloat64, 1, 0, -kPosMax, kPosMax, "m"},
    {"theta", 192, 64, SignalType::kFloat64, 1, 0, -kAngleMax, kAngleMax, "rad"},
    {"psi", 256, 64, SignalType::kFloat64, 1, 0, -kAngleMax, kAngleMax, "rad"},
};

// A mission image (firmware/mission/mission_image.hpp) cut into parts of kMissionPartBytes:
// part k carries image bytes [k * kMissionPartBytes, k * kMissionPartBytes + length), raw,
// after the header below (bytes 6 .. 6 + length; the rest of the 44 zero). Every part but the
// last is full. target 255: every vehicle, else the index of the one vehicle it is for.
inline constexpr std::size_t kMissionPartBytes = 44;  // = kMissionUploadPartBytes
inline constexpr std::size_t kMissionPartHeaderBytes = 6;
inline constexpr SignalDef kMissionUploadSignals[] = {
    {"mission_id", 0, 16, SignalType::kUnsigned, 1, 0, 0, 65535, ""},
    {"target", 16, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"part", 24, 8, SignalType::kUnsigned, 1, 0, 0, 254, ""},
    {"parts", 32, 8, SignalType::kUnsigned, 1, 0, 1, 255, ""},
    {"length", 40, 8, SignalType::kUnsigned, 1, 0, 1, kMissionPartBytes, "B"},
};

// A vehicle's answer to a complete upload (or to one it gave up on): reason 0 = accepted, else
// the MissionReason it was refused for (detail: the PathStatus or ScheduleStatus); state 0 the
// upload was refused (the last good mission stays), 1 pending (flies from its effective time),
// 2 active (being flown).
inline constexpr SignalDef kMissionAckSignals[] = {
    {"mission_id", 0, 16, SignalType::kUnsigned, 1, 0, 0, 65535, ""},
    {"version", 16, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"reason", 24, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"detail", 32, 8, SignalType::kUnsigned, 1, 0, 0, 255, ""},
    {"state", 40, 8, SignalType::kUnsigned, 1, 0, 0, 2, ""},
};

template <std::size_t N>
constexpr std::uint8_t count_of(const SignalDef (&)[N]) {
  return static_cast<std::uint8_t>(N);
}

// --- the catalogue (indexed by MessageKind) -------------------------------------------------
inline constexpr MessageDef kCatalogue[] = {
    {MessageKind::kTimeSync, "TimeSync", 0x010, false, kTimeSyncSignals, count_of(kTimeSyncSignals),
     14, nullptr, 0, 0, 0, 0,
     "Mission clock from the simulator or the fleet master; flags bit 0 = step now (lockstep), bit "
     "1 = end of run; source 0 = mission computer, 1 + v = vehicle v"},
    {MessageKind::kLeaderReference, "LeaderReference", 0x018, false, kLeaderReferenceSignals,
     count_of(kLeaderReferenceSignals), 48, nullptr, 0, 0, 0, 0,
     "Virtual leader helix (27): radius, angular rate, climb rate, centre, initial depth"},
    {MessageKind::kModeCommand, "ModeCommand", 0x020, true, kModeCommandSignals,
     count_of(kModeCommandSignals), 2, nullptr, 0, 0, 0, 0,
     "Requested mode 0 idle, 1 run, 3 safe; scheme 0..3 or 255 = keep"},
    {MessageKind::kParameterCommand, "ParameterCommand", 0x030, true, kParameterCommandSignals,
     count_of(kParameterCommandSignals), 16, nullptr, 0, 0, 0, 0,
     "Parameter 1 nav timeout (s), 2 neighbour timeout (s), 3 recovery hold (s)"},
    {MessageKind::kNavPose, "NavPose", 0x100, true, kNavPoseSignals, count_of(kNavPoseSignals), 48,
     nullptr, 0, 0, 0, 0, "Navigation solution, pose eta; pairs with NavVelocity by stamp"},
    {MessageKind::kNavVelocity, "NavVelocity", 0x110, true, kNavVelocitySignals,
     count_of(kNavVelocitySignals), 48, nullptr, 0, 0, 0, 0,
     "Navigation solution, body velocity nu; pairs with NavPose by stamp"},
    {MessageKind::kForceCommand, "ForceCommand", 0x120, true, kForceCommandSignals,
     count_of(kForceCommandSignals), 48, nullptr, 0, 0, 0, 0,
     "Force and moment command tau for [stamp, stamp + h)"},
    {MessageKind::kControllerStatus, "ControllerStatus", 0x140, true, kControllerStatusSignals,
     count_of(kControllerStatusSignals), 47, nullptr, 0, 0, 0, 0,
     "Mode, solver and perf counters of one vehicle's controller"},
    {MessageKind::kTrajectory, "Trajectory", 0x200, true, kTrajectorySignals,
     count_of(kTrajectorySignals), 14, kTrajectorySampleSignals, count_of(kTrajectorySampleSignals),
     40, static_cast<std::uint8_t>(kMaxHorizon + 1), 1,
     "Predicted pose trajectory, multi-frame transfer: header + length x (x y z theta psi)"},
    {MessageKind::kMissionUpload, "MissionUpload", 0x01C, false, kMissionUploadSignals,
     count_of(kMissionUploadSignals), kMissionPartHeaderBytes + kMissionPartBytes, nullptr, 0, 0, 0,
     0,
     "Part `part` of `parts` of a mission image for vehicle `target` (255: all); bytes 6 .. 6 + "
     "length are image bytes [44 part, 44 part + length)"},
    {MessageKind::kMissionAck, "MissionAck", 0x150, true, kMissionAckSignals,
     count_of(kMissionAckSignals), 6, nullptr, 0, 0, 0, 0,
     "A vehicle's answer to a mission upload: reason 0 accepted, else the MissionReason; state 0 "
     "refused, 1 pending, 2 active"},
};
static_assert(sizeof(kCatalogue) / sizeof(kCatalogue[0]) ==
                  static_cast<std::size_t>(MessageKind::kCount),
              "one catalogue entry per message kind");

inline constexpr std::size_t kMaxPayloadBytes = 14 + 40 * (kMaxHorizon + 1);

constexpr const MessageDef& message_def(MessageKind k) {
  return kCatalogue[static_cast<std::size_t>(k)];
}

constexpr std::uint16_t can_id(MessageKind k, std::uint8_t vehicle) {
  const MessageDef& d = message_def(k);
  return d.per_vehicle ? static_cast<std::uint16_t>(d.base_id | (vehicle & kVehicleIdMask))
                       : d.base_id;
}

// Message kind of a CAN id (and the vehicle field); false for an id that is not ours.
constexpr bool classify_id(std::uint32_t id, MessageKind* kind, std::uint8_t* vehicle) {
  for (const MessageDef& d : kCatalogue) {
    const bool match = d.per_vehicle
                           ? ((id & ~static_cast<std::uint32_t>(kVehicleIdMask)) == d.base_id)
                           : (id == d.base_id);
    if (match) {
      *kind = d.kind;
      *vehicle = d.per_vehicle ? static_cast<std::uint8_t>(id & kVehicleIdMask) : 0;
      return true;
    }
  }
  return false;
}

// Checks the table itself (every signal inside its part, no overlaps); used by a test and a
// static_assert so a wrong edit fails the build.
constexpr bool signals_fit(const SignalDef* s, std::size_t n, std::size_t bytes) {
  for (std::size_t i = 0; i < n; ++i) {
    if (s[i].bits == 0 || s[i].bits > 64) return false;
    if (s[i].type == SignalType::kFloat64 && s[i].bits != 64) return false;
    if (static_cast<std::size_t>(s[i].start_bit) + s[i].bits > bytes * 8) return false;
    for (std::size_t j = 0; j < i; ++j) {
      const bool disjoint = s[j].start_bit + s[j].bits <= s[i].start_bit ||
                            s[i].start_bit + s[i].bits <= s[j].start_bit;
      if (!disjoint) return false;
    }
  }
  return true;
}
constexpr bool catalogue_consistent() {
  for (std::size_t k = 0; k < sizeof(kCatalogue) / sizeof(kCatalogue[0]); ++k) {
    const MessageDef& d = kCatalogue[k];
    if (static_cast<std::size_t>(d.kind) != k) return false;
    if (!signals_fit(d.signals, d.signal_count, d.fixed_bytes)) return false;
    if (d.group_count > 0 && !signals_fit(d.group, d.group_count, d.group_bytes)) return false;
    if (d.fixed_bytes + static_cast<std::size_t>(d.group_bytes) * d.group_max > kMaxPayloadBytes)
      return false;
  }
  return true;
}
static_assert(catalogue_consistent(), "message catalogue layout is inconsistent");

// No id belongs to two messages (a per-vehicle message owns its base and the 15 ids above it).
constexpr bool ids_disjoint() {
  constexpr std::size_t n = sizeof(kCatalogue) / sizeof(kCatalogue[0]);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      const MessageDef& x = kCatalogue[a];
      const MessageDef& y = kCatalogue[b];
      const unsigned xm = x.per_vehicle ? 0x7F0u : 0x7FFu;
      const unsigned ym = y.per_vehicle ? 0x7F0u : 0x7FFu;
      const unsigned m = xm & ym;
      if ((x.base_id & m) == (y.base_id & m)) return false;
    }
  }
  return true;
}
static_assert(ids_disjoint(), "two catalogue messages share a CAN id");

}  // namespace auv::can
