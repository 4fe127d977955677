// Message level of the protocol: typed messages <-> CAN frames.
//   Encoder: packs a message (catalogue layout), picks its CAN id, numbers its transfer and
//            splits it into frames (FD or classic).
//   Decoder: frames -> reassembled transfers -> typed messages, with every rejected frame
//            counted under one DropReason and dropped. Navigation pose and velocity frames are
//            paired by stamp into one NavSolution. Samples older than the last accepted one
//            of the same source, or older than max_age before `now`, are stale.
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
};

class Decoder {
 public:
  Decoder();
  // Only frames of these kinds and vehicles are decoded; others are ignored without being
  // counted (they are someone else's traffic). Default: everything.
  void listen(MessageKind k, std::uint16_t vehicle_mask);
  void listen_none();
  void set_max_age(std::uint64_t us) { max_age_us_ = us; }

  // True if f completed a message, written to *out.
  bool accept(const CanFrame& f, std::uint64_t now_us, Decoded* out);

  const DropCounters& drops() const { return drops_; }
  std::uint32_t accepted() const { return accepted_; }
  std::uint32_t ignored() const { return ignored_; }

 private:
  bool fresh(std::uint64_t* last, bool* have, time_us stamp, std::uint64_t now_us);
  bool finish_unpack(UnpackResult r);

  Reassembler reassembler_;
  DropCounters drops_{};
  std::uint32_t accepted_ = 0;
  std::uint32_t ignored_ = 0;
  std::uint64_t max_age_us_ = 1000000;
  std::array<std::uint16_t, static_cast<std::size_t>(MessageKind::kCount)> listen_mask_{};
  struct PerVehicle {
    NavPose pose;
    NavVelocity vel;
    bool have_pose = false, have_vel = false;
    time_us last_nav = 0, last_traj = 0, last_force = 0, last_status = 0;
    bool have_nav = false, have_traj = false, have_force = false, have_status = false;
  };
  std::array<PerVehicle, kIdVehicles> vehicles_{};
  time_us last_sync_ = 0;
  bool have_sync_ = false;
};

}  // namespace auv::can
