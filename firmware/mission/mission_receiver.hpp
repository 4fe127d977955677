// A vehicle's side of a mission upload: the MissionUpload parts assembled into the mission
// image in a fixed buffer, the image decoded and checked against the vehicle's own
// configuration, and the accepted mission held until its effective time.
//
// Assembly: parts may come in any order; an upload is one (mission id, part count). A part of
// another shape than the upload in progress starts a new upload (the old one, parts missing,
// is answered kIncomplete); a repeated part is counted and ignored; a part that is not full
// but not the last, or an upload larger than the buffer, is counted and dropped (the
// oversize upload answered kMalformed on its last part). When the last missing part arrives the
// image is decoded (decode_mission) and checked (check_mission) and answered: accepted
// (pending until its first step at or after `effective`), or refused with its MissionReason,
// the mission in force untouched. An upload identical to the mission in force (a repeat after
// a lost answer) is answered active and changes nothing.
//
// No heap, every loop bounded by the buffer's size; the caller swaps the mission in
// (take_due) at a step boundary.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/mission/mission_image.hpp"
#include "firmware/msg/vehicle_messages.hpp"

namespace auv {

// The sender's side: the number of parts of an image of `size` bytes (0 if it is empty or has
// more parts than the count field holds), and part k of it.
std::size_t mission_part_count(std::size_t size);
bool make_mission_part(const std::uint8_t* image, std::size_t size, std::uint16_t mission_id,
                       std::uint8_t target, std::size_t k, MissionUploadPart* out);

struct MissionRxCounters {
  std::uint32_t parts = 0;         // parts for this vehicle taken into the buffer
  std::uint32_t other_target = 0;  // parts addressed to another vehicle (not ours: ignored)
  std::uint32_t duplicate = 0;     // a part already received
  std::uint32_t short_part = 0;    // a part not full that is not the upload's last
  std::uint32_t oversize = 0;      // parts of an upload larger than the buffer
  std::uint32_t incomplete = 0;    // uploads abandoned with parts missing
  std::uint32_t accepted = 0;      // complete uploads accepted
  std::uint32_t refused = 0;       // complete uploads refused (decode or check)
  std::uint32_t swaps = 0;         // accepted missions swapped in
};

class MissionReceiver {
 public:
  static constexpr std::size_t kPartBytes = kMissionUploadPartBytes;
  static constexpr std::size_t kMaxParts = (kMissionMaxBytes + kPartBytes - 1) / kPartBytes;
  static_assert(kMaxParts <= 255, "a mission's part count must fit its 8-bit field");

  void reset();
  // A part addressed to `vehicle` (or to all). Writes up to two answers to acks[] (an
  // abandoned upload's, then this one's) and returns how many.
  std::size_t on_part(const MissionUploadPart& p, std::uint8_t vehicle, const ControllerConfig& c,
                      MissionAck (&acks)[2]);
  // True (once) if an accepted mission is due at step time t; its path and schedule are then
  // pending_path() / pending_schedule() until the next accepted upload, and it is the mission
  // in force (active_ack()).
  bool take_due(time_us t);
  bool has_pending() const { return pending_; }
  const ReferencePath& pending_path() const { return path_; }
  const OffsetSchedule& pending_schedule() const { return schedule_; }
  // The answer for the mission in force (state kActive), after take_due().
  MissionAck active_ack() const;
  const MissionRxCounters& counters() const { return counters_; }

 private:
  struct Identity {
    std::uint16_t id = 0;
    std::uint8_t version = 0;
    std::uint16_t crc = 0;
  };
  void start_upload(const MissionUploadPart& p);
  bool part_received(std::size_t k) const { return ((have_[k / 32] >> (k % 32)) & 1u) != 0; }
  MissionAck finish(const ControllerConfig& c);

  std::array<std::uint8_t, kMissionMaxBytes> image_{};
  std::array<std::uint32_t, (kMaxParts + 31) / 32> have_{};
  bool assembling_ = false;
  std::uint16_t upload_id_ = 0;
  std::uint8_t upload_parts_ = 0;
  std::size_t received_ = 0;
  std::size_t size_ = 0;  // known once the last part arrived

  ReferencePath path_{};
  OffsetSchedule schedule_{};
  bool pending_ = false;
  time_us effective_ = 0;
  Identity pending_id_{};
  bool have_active_ = false;
  Identity active_{};
  MissionRxCounters counters_{};
};

}  // namespace auv
