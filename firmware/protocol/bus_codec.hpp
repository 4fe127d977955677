// Message level of the protocol: typed messages <-> CAN frames.
//   Encoder: packs a message (catalogue layout), picks its CAN id, numbers its transfer and
//            splits it into frames (FD or classic).
//   Decoder: frames -> reassembled transfers -> typed messages, with every rejected frame
//            counted under one DropReason and dropped. Navigation pose and velocity are paired
//            into one NavSolution: a velocity pairs only with the pose received just before it
//            with the same stamp and the same transfer id (the encoder numbers both halves of
//            a sample alike); any other half is an orphan. Samples older than the last
//            accepted one of the same source, or older than max_age before `now`, are stale;
//            samples stamped more than max_future after `now` are refused (so one wild stamp
//            cannot make every later genuine sample look stale). TimeSyncs must not go back,
//            must come from the configured source, and must not lead `now` by more than
//            max_future; the first (which sets the clock) may lead it further only when the
//            next sync confirms it (accept_sync), so one wild first sync cannot latch the clock.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/msg/messages.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "firmware/protocol/catalogue.hpp"
#include "firmware/protocol/codec.hpp"
#include "firmware/protocol/transfer.hpp"

namespace auv::can {

class Encoder {
 public:
  explicit Encoder(FrameMode mode = FrameMode::kFd) : mode_(mode) {}
  FrameMode mode() const { return mode_; }
  // Back to the state of Encoder(mode) (transfer ids from 0), in place.
  void reset(FrameMode mode) {
    mode_ = mode;
    for (auto& per_kind : transfer_id_) per_kind.fill(0);
  }

  // Each returns the number of frames written to frames[0, max) (0: value out of range or
  // too many frames; nothing should be sent then).
  std::size_t encode(const TimeSync& m, CanFrame* frames, std::size_t max);
  std::size_t encode(const LeaderReference& m, CanFrame* frames, std::size_t max);
  std::size_t encode(std::uint8_t vehicle, const ModeCommand& m, CanFrame* frames, std::size_t max);
  std::size_t encode(std::uint8_t vehicle, const ParameterCommand& m, CanFrame* frames,
                     std::size_t max);
  // NavPose then NavVelocity, same stamp.
  std::size_t encode(std::uint8_t vehicle, const NavSolution& m, CanFrame* frames, std::size_t max);
  std::size_t encode(std::uint8_t vehicle, const ForceCommand& m, CanFrame* frames,
                     std::size_t max);
  std::size_t encode(std::uint8_t vehicle, const ControllerStatusMsg& m, CanFrame* frames,
                     std::size_t max);
  std::size_t encode(const TrajectoryBroadcast& m, CanFrame* frames, std::size_t max);
  std::size_t encode(const MissionUploadPart& m, CanFrame* frames, std::size_t max);
  std::size_t encode(std::uint8_t vehicle, const MissionAck& m, CanFrame* frames, std::size_t max);

 private:
  std::size_t emit(MessageKind k, std::uint8_t vehicle, const std::uint8_t* payload, std::size_t n,
                   CanFrame* frames, std::size_t max);
  FrameMode mode_;
  std::array<std::array<std::uint8_t, kIdVehicles>, static_cast<std::size_t>(MessageKind::kCount)>
      transfer_id_{};
  std::array<std::uint8_t, kMaxPayloadBytes> scratch_{};
};

enum class DecodedType : std::uint8_t {
  kTimeSync,
  kLeaderReference,
  kModeCommand,
  kParameterCommand,
  kNav,  // a complete NavSolution (pose + velocity of the same stamp)
  kForce,
  kStatus,
  kTrajectory,
  kMissionUpload,
  kMissionAck,
};

struct Decoded {
  DecodedType type = DecodedType::kTimeSync;
  std::uint8_t vehicle = 0;  // the id's vehicle field (per-vehicle messages)
  TimeSync sync;
  LeaderReference leader;
  ModeCommand mode;
  ParameterCommand param;
  NavSolution nav;
  ForceCommand force;
  ControllerStatusMsg status;
  TrajectoryBroadcast trajectory;
  MissionUploadPart upload;
  MissionAck ack;
};

class Decoder {
 public:
  Decoder();
  // Only frames of these kinds and vehicles are decoded; others are ignored without being
  // counted (they are someone else's traffic). Default: everything.
  void listen(MessageKind k, std::uint16_t vehicle_mask);
  void listen_none();
  void set_max_age(std::uint64_t us) { max_age_us_ = us; }
  // Largest lead of a stamp over the receive time `now` (default: no limit).
  void set_max_future(std::uint64_t us) { max_future_us_ = us; }
  // Only TimeSyncs whose source is `node` are accepted (default kAnySource: every source).
  static constexpr std::uint16_t kAnySource = 0xFFFF;
  void set_time_source(std::uint16_t node) { time_source_ = node; }
  // Back to the state of a new Decoder (listen masks, limits and counters included), in place.
  void reset();

  // True if f completed a message, written to *out.
  bool accept(const CanFrame& f, std::uint64_t now_us, Decoded* out);

  const DropCounters& drops() const { return drops_; }
  std::uint32_t accepted() const { return accepted_; }
  std::uint32_t ignored() const { return ignored_; }

 private:
  bool fresh(std::uint64_t* last, bool* have, time_us stamp, std::uint64_t now_us);
  bool finish_unpack(UnpackResult r);
  bool accept_sync(const TimeSync& m, std::uint64_t now_us);
  bool accept_nav_half(MessageKind kind, const std::uint8_t* p, std::size_t n, std::uint64_t now_us,
                       std::uint8_t vehicle, Decoded* out);

  Reassembler reassembler_;
  DropCounters drops_{};
  std::uint32_t accepted_ = 0;
  std::uint32_t ignored_ = 0;
  std::uint64_t max_age_us_ = 1000000;
  static constexpr std::uint64_t kNoFutureLimit = ~std::uint64_t{0};
  std::uint64_t max_future_us_ = kNoFutureLimit;
  std::uint16_t time_source_ = kAnySource;
  std::array<std::uint16_t, static_cast<std::size_t>(MessageKind::kCount)> listen_mask_{};
  struct PerVehicle {
    NavPose pose;
    std::uint8_t pose_transfer_id = 0;
    bool have_pose = false;
    time_us last_nav = 0, last_traj = 0, last_force = 0, last_status = 0;
    bool have_nav = false, have_traj = false, have_force = false, have_status = false;
  };
  std::array<PerVehicle, kIdVehicles> vehicles_{};
  time_us last_sync_ = 0;
  bool have_sync_ = false;
  // A first sync too far ahead of the receive clock, waiting for the next one to confirm it.
  time_us sync_candidate_ = 0;
  std::uint64_t sync_candidate_rx_ = 0;
  bool have_sync_candidate_ = false;
};

}  // namespace auv::can
