#include "firmware/mission/mission_receiver.hpp"

namespace auv {

std::size_t mission_part_count(std::size_t size) {
  const std::size_t n = (size + kMissionUploadPartBytes - 1) / kMissionUploadPartBytes;
  return n <= 255 ? n : 0;
}

bool make_mission_part(const std::uint8_t* image, std::size_t size, std::uint16_t mission_id,
                       std::uint8_t target, std::size_t k, MissionUploadPart* out) {
  const std::size_t parts = mission_part_count(size);
  if (k >= parts) return false;
  const std::size_t at = k * kMissionUploadPartBytes;
  const std::size_t len = size - at < kMissionUploadPartBytes ? size - at : kMissionUploadPartBytes;
  out->mission_id = mission_id;
  out->target = target;
  out->part = static_cast<std::uint8_t>(k);
  out->parts = static_cast<std::uint8_t>(parts);
  out->length = static_cast<std::uint8_t>(len);
  out->data.fill(0);
  for (std::size_t b = 0; b < len; ++b) out->data[b] = image[at + b];
  return true;
}

void MissionReceiver::reset() {
  have_.fill(0);
  assembling_ = false;
  upload_id_ = 0;
  upload_parts_ = 0;
  received_ = 0;
  size_ = 0;
  pending_ = false;
  effective_ = 0;
  pending_id_ = Identity{};
  have_active_ = false;
  active_ = Identity{};
  counters_ = MissionRxCounters{};
}

void MissionReceiver::start_upload(const MissionUploadPart& p) {
  have_.fill(0);
  assembling_ = true;
  upload_id_ = p.mission_id;
  upload_parts_ = p.parts;
  received_ = 0;
  size_ = 0;
}

std::size_t MissionReceiver::on_part(const MissionUploadPart& p, std::uint8_t vehicle,
                                     const ControllerConfig& c, MissionAck (&acks)[2]) {
  if (p.target != kMissionTargetAll && p.target != vehicle) {
    ++counters_.other_target;
    return 0;
  }
  std::size_t n = 0;
  if (p.part >= p.parts || p.length == 0 || p.length > kPartBytes) {
    ++counters_.short_part;  // (the decoder refuses these; a direct caller may not)
    return 0;
  }
  const bool last = p.part + 1 == p.parts;
  if (!last && p.length != kPartBytes) {
    ++counters_.short_part;
    return 0;
  }
  const std::size_t at = static_cast<std::size_t>(p.part) * kPartBytes;
  const std::size_t total_min = static_cast<std::size_t>(p.parts - 1) * kPartBytes + 1;
  if (total_min > kMissionMaxBytes || at + p.length > kMissionMaxBytes) {
    ++counters_.oversize;
    if (last) {
      acks[n].mission_id = p.mission_id;
      acks[n].version = 0;
      acks[n].reason = static_cast<std::uint8_t>(MissionReason::kMalformed);
      acks[n].detail = 0;
      acks[n].state = MissionState::kRefused;
      ++n;
      ++counters_.refused;
    }
    return n;
  }
  if (!assembling_ || p.mission_id != upload_id_ || p.parts != upload_parts_) {
    if (assembling_ && received_ > 0) {
      ++counters_.incomplete;
      acks[n].mission_id = upload_id_;
      acks[n].version = image_[0];
      acks[n].reason = static_cast<std::uint8_t>(MissionReason::kIncomplete);
      acks[n].detail = 0;
      acks[n].state = MissionState::kRefused;
      ++n;
    }
    start_upload(p);
  }
  if (part_received(p.part)) {
    ++counters_.duplicate;
    return n;
  }
  for (std::size_t k = 0; k < p.length; ++k) image_[at + k] = p.data[k];
  have_[p.part / 32] |= 1u << (p.part % 32);
  ++received_;
  ++counters_.parts;
  if (last) size_ = at + p.length;
  if (received_ == upload_parts_) {
    assembling_ = false;
    acks[n++] = finish(c);
  }
  return n;
}

MissionAck MissionReceiver::finish(const ControllerConfig& c) {
  MissionAck ack;
  ack.mission_id = upload_id_;
  ack.version = image_[0];
  Identity got;
  got.id = upload_id_;
  got.version = image_[0];
  got.crc =
      size_ >= 2 ? static_cast<std::uint16_t>((image_[size_ - 2] << 8) | image_[size_ - 1]) : 0;
  // The decoded image lives on the stack for the check only (about 0.6 KB on the MCU build,
  // 1.7 KB on the host): a member would cost its RAM for good.
  Mission mission;
  MissionVerdict v = decode_mission(image_.data(), size_, &mission);
  if (v.reason == MissionReason::kOk && mission.id != upload_id_) {
    v.reason = MissionReason::kMalformed;  // the parts and the image name different missions
  }
  if (v.reason == MissionReason::kOk && have_active_ && !pending_ && got.id == active_.id &&
      got.version == active_.version && got.crc == active_.crc) {
    ack.state = MissionState::kActive;  // the mission in force again: nothing changes
    ++counters_.accepted;
    return ack;
  }
  // check_mission writes path_ and schedule_ only on acceptance, so a refusal leaves a pending
  // mission as it was.
  if (v.reason == MissionReason::kOk) v = check_mission(mission, c, &path_, &schedule_);
  ack.reason = static_cast<std::uint8_t>(v.reason);
  ack.detail = v.detail;
  if (v.reason != MissionReason::kOk) {
    ack.state = MissionState::kRefused;
    ++counters_.refused;
    return ack;
  }
  pending_ = true;
  effective_ = mission.effective;
  pending_id_ = got;
  ack.state = MissionState::kPending;
  ++counters_.accepted;
  return ack;
}

bool MissionReceiver::take_due(time_us t) {
  if (!pending_ || t < effective_) return false;
  pending_ = false;
  have_active_ = true;
  active_ = pending_id_;
  ++counters_.swaps;
  return true;
}

MissionAck MissionReceiver::active_ack() const {
  MissionAck a;
  a.mission_id = active_.id;
  a.version = active_.version;
  a.state = have_active_ ? MissionState::kActive : MissionState::kRefused;
  return a;
}

}  // namespace auv
