// Transfers over CAN in the style of Cyphal/CAN and DroneCAN: every frame ends with a tail byte
//   bit 7 start of transfer, bit 6 end of transfer, bit 5 toggle, bits 4..0 transfer id,
// a transfer that does not fit one frame is split, its payload followed by a CRC-16/CCITT-FALSE
// (big-endian, over payload and padding), the toggle starting at 1 and alternating. CAN FD
// frames are padded with zeros to a valid FD length (before the CRC of the last frame).
// Purely reactive: time comes from the caller, all memory is owned by the objects.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/protocol/catalogue.hpp"
#include "hal/can_frame.hpp"

namespace auv::can {

inline constexpr std::uint8_t kTailStart = 0x80;
inline constexpr std::uint8_t kTailEnd = 0x40;
inline constexpr std::uint8_t kTailToggle = 0x20;
inline constexpr std::uint8_t kTransferIdMask = 0x1F;

// Largest transfer: the biggest payload, its CRC, and one frame of padding.
inline constexpr std::size_t kMaxTransferBytes = kMaxPayloadBytes + 2 + kFdMaxLen;
// Frames of the largest transfer in classic CAN (7 data bytes per frame).
inline constexpr std::size_t kMaxFramesPerTransfer = (kMaxPayloadBytes + 2 + 6) / 7;

// Splits payload[0, n) into frames[0, return) (at most max_frames). Returns 0 if it does not fit.
std::size_t make_frames(std::uint16_t id, std::uint8_t transfer_id, FrameMode mode,
                        const std::uint8_t* payload, std::size_t n, CanFrame* frames,
                        std::size_t max_frames);

// Why a frame or transfer was dropped. Each reason has its own counter.
enum class DropReason : std::uint8_t {
  kMalformed = 0,  // no tail byte, invalid length, extended id, bad toggle at start
  kTruncated,      // transfer abandoned before its end frame, or payload too short
  kOutOfRange,     // a signal outside its catalogue range or non-finite
  kDuplicate,      // a repeated frame (same toggle) or a repeated transfer (same id)
  kReordered,      // a continuation frame without its start, or of another transfer
  kStale,          // older than the last accepted sample, or a transfer that timed out
  kCrc,            // multi-frame CRC mismatch
  kNoSession,      // no free reassembly slot
  kOverflow,       // transfer longer than the largest message
  kUnknownId,      // an 11-bit id that is not in the catalogue
  kFuture,         // stamped further ahead of the receive time than the decoder's tolerance
  kSource,         // a TimeSync from a node other than the configured time master
  kOrphan,         // a navigation half without its partner (pose and velocity must pair)
  kCount
};

constexpr const char* drop_reason_name(DropReason r) {
  switch (r) {
    case DropReason::kMalformed:
      return "malformed";
    case DropReason::kTruncated:
      return "truncated";
    case DropReason::kOutOfRange:
      return "out_of_range";
    case DropReason::kDuplicate:
      return "duplicate";
    case DropReason::kReordered:
      return "reordered";
    case DropReason::kStale:
      return "stale";
    case DropReason::kCrc:
      return "crc";
    case DropReason::kNoSession:
      return "no_session";
    case DropReason::kOverflow:
      return "overflow";
    case DropReason::kUnknownId:
      return "unknown_id";
    case DropReason::kFuture:
      return "future";
    case DropReason::kSource:
      return "source";
    case DropReason::kOrphan:
      return "orphan";
    case DropReason::kCount:
      break;
  }
  return "?";
}

struct DropCounters {
  std::array<std::uint32_t, static_cast<std::size_t>(DropReason::kCount)> count{};
  void add(DropReason r) { ++count[static_cast<std::size_t>(r)]; }
  std::uint32_t operator[](DropReason r) const { return count[static_cast<std::size_t>(r)]; }
  std::uint32_t total() const {
    std::uint32_t t = 0;
    for (std::uint32_t c : count) t += c;
    return t;
  }
};

// Largest payload of a message without a repeated group (every kind but the trajectory), and
// the reassembly buffer such a transfer needs (payload, CRC, one frame of padding).
constexpr std::size_t max_fixed_payload_bytes() {
  std::size_t m = 0;
  // "No group" is tested by its count: GCC does not fold a pointer comparison with nullptr in a
  // constant expression under the sanitizers.
  for (const MessageDef& d : kCatalogue) {
    if (d.group_count == 0 && d.fixed_bytes > m) m = d.fixed_bytes;
  }
  return m;
}
inline constexpr std::size_t kMaxFixedTransferBytes = max_fixed_payload_bytes() + 2 + kFdMaxLen;

// Reassembles transfers per CAN id. A completed transfer's payload (padding included, CRC
// removed) is valid until the next call to accept(). Its transfer id becomes the one later
// repeats are compared with only when the caller commit()s it (after the payload decoded), so a
// short or undecodable frame on a node's id cannot make that node's next real transfer look
// like a duplicate.
//
// One session per CAN id, in two pools sized at compile time: LargeSessions with a buffer for
// the largest transfer (kMaxTransferBytes: any message, the trajectory included) and
// SmallSessions with one for the messages without a repeated group (kMaxFixedTransferBytes).
// An id of a message without a group takes a small session while one is free, else a large one;
// a trajectory id only a large one. Out of sessions (none free, none idle for kTimeoutUs), a
// frame is dropped as kNoSession.
template <std::size_t LargeSessions, std::size_t SmallSessions>
class BasicReassembler {
 public:
  static constexpr std::size_t kLargeSessions = LargeSessions;
  static constexpr std::size_t kSmallSessions = SmallSessions;
  static constexpr std::size_t kSessions = LargeSessions + SmallSessions;
  static constexpr std::uint64_t kTimeoutUs = 2000000;  // Cyphal's default transfer-id timeout
  static_assert(LargeSessions > 0, "trajectories need at least one large session");

  enum class Result : std::uint8_t { kComplete, kInProgress, kDropped };

  // now_us: the caller's clock (monotonic). On kDropped, *reason says why.
  Result accept(const CanFrame& f, std::uint64_t now_us, DropReason* reason);
  const std::uint8_t* payload() const { return payload_; }
  // Transfer id of the transfer accept() completed last.
  std::uint8_t transfer_id() const { return completed_tid_; }
  std::size_t payload_size() const { return payload_size_; }
  void reset();
  // Records the transfer just completed by accept() as received (duplicate detection). Without
  // it the next transfer with the same transfer id is accepted again.
  void commit();
  // Transfers abandoned (a new start frame arrived before their end) since the last call.
  std::uint32_t take_abandoned() {
    const std::uint32_t n = abandoned_;
    abandoned_ = 0;
    return n;
  }

 private:
  struct Session {
    bool used = false;
    bool in_progress = false;
    bool have_last = false;  // a transfer has completed (or is being ignored as a duplicate)
    bool ignoring = false;   // continuation frames of a duplicate transfer are dropped
    bool next_toggle = true;
    std::uint8_t transfer_id = 0;
    std::uint8_t last_transfer_id = 0;
    std::uint16_t id = 0;
    std::uint16_t size = 0;
    std::uint64_t start_us = 0;
    std::uint64_t last_us = 0;  // last activity, for eviction and the duplicate window
  };
  // sessions_[0, LargeSessions) own large_buf_, the rest small_buf_ (an index, not a pointer:
  // the object stays copyable).
  std::uint8_t* buffer(const Session* s) {
    const std::size_t k = static_cast<std::size_t>(s - sessions_.data());
    return k < LargeSessions ? large_buf_[k].data() : small_buf_[k - LargeSessions].data();
  }
  std::size_t capacity(const Session* s) const {
    return static_cast<std::size_t>(s - sessions_.data()) < LargeSessions ? kMaxTransferBytes
                                                                          : kMaxFixedTransferBytes;
  }
  Session* session_for(std::uint16_t id, std::uint64_t now_us);

  std::array<Session, kSessions> sessions_{};
  std::array<std::array<std::uint8_t, kMaxTransferBytes>, LargeSessions> large_buf_{};
  std::array<std::array<std::uint8_t, kMaxFixedTransferBytes>, SmallSessions> small_buf_{};
  Session* completed_ = nullptr;  // the session accept() just completed, until commit()
  std::uint8_t completed_tid_ = 0;
  const std::uint8_t* payload_ = nullptr;
  std::size_t payload_size_ = 0;
  std::uint32_t abandoned_ = 0;
};

// The general reassembler (the SIL's decoders, tools, monitors: any traffic): 40 large sessions.
using GeneralReassembler = BasicReassembler<40, 0>;
// The one a vehicle's decoder needs (VehicleApp::init listens to the TimeSync, the leader
// reference, the mission uploads, its own mode, parameter, pose and velocity ids, and its
// neighbours' trajectories): a large session per neighbour and a small one per other id.
inline constexpr std::size_t kVehicleFixedIds = 7;
using VehicleReassembler = BasicReassembler<kMaxNeighbours, kVehicleFixedIds>;

// The decoder's reassembler: sized for one vehicle where the build says so
// (AUV_CAN_VEHICLE_DECODER, the MCU images: a third of a kilobyte per session instead of 40 of
// almost a kilobyte each), else the general one.
#if defined(AUV_CAN_VEHICLE_DECODER)
using Reassembler = VehicleReassembler;
#else
using Reassembler = GeneralReassembler;
#endif

}  // namespace auv::can
