// Typed pack/unpack of every catalogue message to/from a transfer payload. All layout comes
// from catalogue.hpp; this file only maps struct fields to the signal order of each table.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/msg/messages.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "firmware/protocol/catalogue.hpp"

namespace auv::can {

// Why a payload was rejected (the decoder counts each reason separately).
enum class UnpackResult : std::uint8_t {
  kOk = 0,
  kTruncated,   // fewer bytes than the message (or its declared sample count) needs
  kMalformed,   // more bytes than the message plus at most one frame of padding
  kOutOfRange,  // a signal outside its catalogue range, or not finite
};

struct NavPose {
  time_us stamp = 0;
  Vec5 eta = Vec5::Zero();
};
struct NavVelocity {
  time_us stamp = 0;
  Vec5 nu = Vec5::Zero();
};

// pack_*: writes the payload into buf (capacity cap), returns its size in bytes, or 0 if a
// value is outside its catalogue range (nothing is sent) or cap is too small.
std::size_t pack(const TimeSync& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const LeaderReference& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const ModeCommand& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const ParameterCommand& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const NavPose& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const NavVelocity& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const ForceCommand& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const ControllerStatusMsg& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const TrajectoryBroadcast& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const MissionUploadPart& m, std::uint8_t* buf, std::size_t cap);
std::size_t pack(const MissionAck& m, std::uint8_t* buf, std::size_t cap);

// unpack: n is the number of payload bytes received (padding included). Reads only buf[0, n).
// On any result but kOk the contents of *out are unspecified (callers drop the message).
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, TimeSync* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, LeaderReference* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ModeCommand* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ParameterCommand* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, NavPose* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, NavVelocity* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ForceCommand* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ControllerStatusMsg* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, TrajectoryBroadcast* out);
// A part's data bytes beyond `length` must be zero (kMalformed otherwise).
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, MissionUploadPart* out);
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, MissionAck* out);

}  // namespace auv::can
