#include "firmware/protocol/bus_codec.hpp"

namespace auv::can {

std::size_t Encoder::emit(MessageKind k, std::uint8_t vehicle, const std::uint8_t* payload,
                          std::size_t n, CanFrame* frames, std::size_t max) {
  if (n == 0 || vehicle >= kIdVehicles) return 0;
  std::uint8_t& tid = transfer_id_[static_cast<std::size_t>(k)][vehicle];
  const std::size_t count = make_frames(can_id(k, vehicle), tid, mode_, payload, n, frames, max);
  if (count > 0) tid = static_cast<std::uint8_t>((tid + 1) & kTransferIdMask);
  return count;
}

std::size_t Encoder::encode(const TimeSync& m, CanFrame* frames, std::size_t max) {
  return emit(MessageKind::kTimeSync, 0, scratch_.data(), pack(m, scratch_.data(), scratch_.size()),
              frames, max);
}
std::size_t Encoder::encode(const LeaderReference& m, CanFrame* frames, std::size_t max) {
  return emit(MessageKind::kLeaderReference, 0, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(std::uint8_t vehicle, const ModeCommand& m, CanFrame* frames,
                            std::size_t max) {
  return emit(MessageKind::kModeCommand, vehicle, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(std::uint8_t vehicle, const ParameterCommand& m, CanFrame* frames,
                            std::size_t max) {
  return emit(MessageKind::kParameterCommand, vehicle, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(std::uint8_t vehicle, const NavSolution& m, CanFrame* frames,
                            std::size_t max) {
  NavPose pose;
  pose.stamp = m.stamp;
  pose.eta = m.eta;
  NavVelocity vel;
  vel.stamp = m.stamp;
  vel.nu = m.nu;
  if (vehicle >= kIdVehicles) return 0;
  // Both halves carry the same transfer id: the receiver pairs them by stamp and transfer id.
  auto& tids = transfer_id_;
  tids[static_cast<std::size_t>(MessageKind::kNavVelocity)][vehicle] =
      tids[static_cast<std::size_t>(MessageKind::kNavPose)][vehicle];
  // Both halves are checked before either is sent, so a bad sample sends nothing.
  std::array<std::uint8_t, 64> second{};
  const std::size_t n1 = pack(pose, scratch_.data(), scratch_.size());
  const std::size_t n2 = pack(vel, second.data(), second.size());
  if (n1 == 0 || n2 == 0) return 0;
  const std::size_t a = emit(MessageKind::kNavPose, vehicle, scratch_.data(), n1, frames, max);
  if (a == 0) return 0;
  const std::size_t b =
      emit(MessageKind::kNavVelocity, vehicle, second.data(), n2, frames + a, max - a);
  return b == 0 ? 0 : a + b;
}
std::size_t Encoder::encode(std::uint8_t vehicle, const ForceCommand& m, CanFrame* frames,
                            std::size_t max) {
  return emit(MessageKind::kForceCommand, vehicle, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(std::uint8_t vehicle, const ControllerStatusMsg& m, CanFrame* frames,
                            std::size_t max) {
  return emit(MessageKind::kControllerStatus, vehicle, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(const TrajectoryBroadcast& m, CanFrame* frames, std::size_t max) {
  return emit(MessageKind::kTrajectory, m.vehicle_index, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}

std::size_t Encoder::encode(const MissionUploadPart& m, CanFrame* frames, std::size_t max) {
  return emit(MessageKind::kMissionUpload, 0, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}
std::size_t Encoder::encode(std::uint8_t vehicle, const MissionAck& m, CanFrame* frames,
                            std::size_t max) {
  return emit(MessageKind::kMissionAck, vehicle, scratch_.data(),
              pack(m, scratch_.data(), scratch_.size()), frames, max);
}

Decoder::Decoder() {
  for (std::uint16_t& m : listen_mask_) m = 0xFFFF;
}

void Decoder::reset() {
  reassembler_.reset();
  drops_ = DropCounters{};
  accepted_ = 0;
  ignored_ = 0;
  max_age_us_ = 1000000;
  max_future_us_ = kNoFutureLimit;
  time_source_ = kAnySource;
  for (std::uint16_t& m : listen_mask_) m = 0xFFFF;
  for (PerVehicle& v : vehicles_) {
    v.have_pose = false;
    v.have_nav = v.have_traj = v.have_force = v.have_status = false;
    v.last_nav = v.last_traj = v.last_force = v.last_status = 0;
  }
  last_sync_ = 0;
  have_sync_ = false;
  sync_candidate_ = 0;
  sync_candidate_rx_ = 0;
  have_sync_candidate_ = false;
}

void Decoder::listen(MessageKind k, std::uint16_t vehicle_mask) {
  listen_mask_[static_cast<std::size_t>(k)] = vehicle_mask;
}

void Decoder::listen_none() {
  for (std::uint16_t& m : listen_mask_) m = 0;
}

bool Decoder::fresh(std::uint64_t* last, bool* have, time_us stamp, std::uint64_t now_us) {
  if (max_future_us_ != kNoFutureLimit && stamp > now_us + max_future_us_) {
    drops_.add(DropReason::kFuture);
    return false;
  }
  if ((*have && stamp <= *last) || stamp + max_age_us_ < now_us) {
    drops_.add(DropReason::kStale);
    return false;
  }
  *last = stamp;
  *have = true;
  return true;
}

bool Decoder::accept_sync(const TimeSync& m, std::uint64_t now_us) {
  if (time_source_ != kAnySource && m.source != time_source_) {
    drops_.add(DropReason::kSource);
    return false;
  }
  if (have_sync_) {
    // Later syncs must neither go back nor lead the receive time by more than the tolerance.
    if (m.time < last_sync_) {
      drops_.add(DropReason::kStale);
      return false;
    }
    if (max_future_us_ != kNoFutureLimit && m.time > now_us + max_future_us_) {
      drops_.add(DropReason::kFuture);
      return false;
    }
  } else if (max_future_us_ != kNoFutureLimit && m.time > now_us + max_future_us_) {
    // The first sync sets the clock. One no further ahead of the receive clock than the
    // tolerance (a lockstep vehicle from boot) is taken at once; one further ahead (a
    // free-running vehicle, whose receive clock is time since boot, or a vehicle restarted
    // mid-mission) is taken only when the next sync confirms it: not behind it, and ahead of
    // it by no more than the receive time elapsed plus the tolerance. Else the newer one
    // becomes the candidate, so one wild sync cannot latch the clock.
    const std::uint64_t elapsed = now_us > sync_candidate_rx_ ? now_us - sync_candidate_rx_ : 0;
    const bool confirmed = have_sync_candidate_ && m.time >= sync_candidate_ &&
                           m.time - sync_candidate_ <= elapsed + max_future_us_;
    if (!confirmed) {
      sync_candidate_ = m.time;
      sync_candidate_rx_ = now_us;
      have_sync_candidate_ = true;
      drops_.add(DropReason::kFuture);
      return false;
    }
  }
  last_sync_ = m.time;
  have_sync_ = true;
  have_sync_candidate_ = false;
  return true;
}

bool Decoder::accept_nav_half(MessageKind kind, const std::uint8_t* p, std::size_t n,
                              std::uint64_t now_us, std::uint8_t vehicle, Decoded* out) {
  PerVehicle& pv = vehicles_[vehicle];
  const std::uint8_t tid = reassembler_.transfer_id();
  if (kind == MessageKind::kNavPose) {
    NavPose pose;
    if (!finish_unpack(unpack(p, n, &pose))) return false;
    reassembler_.commit();
    if (pv.have_pose) drops_.add(DropReason::kOrphan);  // its velocity half never came
    pv.pose = pose;
    pv.pose_transfer_id = tid;
    pv.have_pose = true;
    return false;
  }
  NavVelocity vel;
  if (!finish_unpack(unpack(p, n, &vel))) return false;
  reassembler_.commit();
  // The velocity half follows its pose: same stamp, same transfer id. Anything else is an
  // orphan (dropped; a pending pose keeps waiting for its own half).
  if (!pv.have_pose || pv.pose.stamp != vel.stamp || pv.pose_transfer_id != tid) {
    drops_.add(DropReason::kOrphan);
    return false;
  }
  pv.have_pose = false;
  if (!fresh(&pv.last_nav, &pv.have_nav, vel.stamp, now_us)) return false;
  out->nav.stamp = vel.stamp;
  out->nav.eta = pv.pose.eta;
  out->nav.nu = vel.nu;
  out->type = DecodedType::kNav;
  return true;
}

bool Decoder::finish_unpack(UnpackResult r) {
  switch (r) {
    case UnpackResult::kOk:
      return true;
    case UnpackResult::kTruncated:
      drops_.add(DropReason::kTruncated);
      return false;
    case UnpackResult::kMalformed:
      drops_.add(DropReason::kMalformed);
      return false;
    case UnpackResult::kOutOfRange:
      drops_.add(DropReason::kOutOfRange);
      return false;
  }
  return false;
}

bool Decoder::accept(const CanFrame& f, std::uint64_t now_us, Decoded* out) {
  MessageKind kind{};
  std::uint8_t vehicle = 0;
  if (f.extended || f.id > 0x7FF) {
    drops_.add(DropReason::kMalformed);
    return false;
  }
  if (!classify_id(f.id, &kind, &vehicle)) {
    drops_.add(DropReason::kUnknownId);
    return false;
  }
  const std::uint16_t mask = listen_mask_[static_cast<std::size_t>(kind)];
  if (!message_def(kind).per_vehicle ? mask == 0 : ((mask >> vehicle) & 1u) == 0) {
    ++ignored_;
    return false;
  }
  DropReason reason = DropReason::kMalformed;
  const Reassembler::Result r = reassembler_.accept(f, now_us, &reason);
  const std::uint32_t lost = reassembler_.take_abandoned();
  for (std::uint32_t k = 0; k < lost && k < 64; ++k) drops_.add(DropReason::kTruncated);
  if (r == Reassembler::Result::kDropped) {
    drops_.add(reason);
    return false;
  }
  if (r != Reassembler::Result::kComplete) return false;

  const std::uint8_t* p = reassembler_.payload();
  const std::size_t n = reassembler_.payload_size();
  PerVehicle& pv = vehicles_[vehicle];
  out->vehicle = vehicle;
  // Each case unpacks, commits the transfer id (only a decodable transfer counts as received,
  // for duplicate detection) and then judges the content.
  bool ok = false;
  switch (kind) {
    case MessageKind::kTimeSync:
      if (!finish_unpack(unpack(p, n, &out->sync))) return false;
      reassembler_.commit();
      if (!accept_sync(out->sync, now_us)) return false;
      out->type = DecodedType::kTimeSync;
      ok = true;
      break;
    case MessageKind::kLeaderReference:
      ok = finish_unpack(unpack(p, n, &out->leader));
      out->type = DecodedType::kLeaderReference;
      break;
    case MessageKind::kModeCommand:
      ok = finish_unpack(unpack(p, n, &out->mode));
      out->type = DecodedType::kModeCommand;
      break;
    case MessageKind::kParameterCommand:
      ok = finish_unpack(unpack(p, n, &out->param));
      out->type = DecodedType::kParameterCommand;
      break;
    case MessageKind::kNavPose:
    case MessageKind::kNavVelocity:
      ok = accept_nav_half(kind, p, n, now_us, vehicle, out);
      break;
    case MessageKind::kForceCommand:
      if (!finish_unpack(unpack(p, n, &out->force))) return false;
      reassembler_.commit();
      if (!fresh(&pv.last_force, &pv.have_force, out->force.stamp, now_us)) return false;
      out->type = DecodedType::kForce;
      ok = true;
      break;
    case MessageKind::kControllerStatus:
      if (!finish_unpack(unpack(p, n, &out->status))) return false;
      reassembler_.commit();
      if (!fresh(&pv.last_status, &pv.have_status, out->status.stamp, now_us)) return false;
      out->type = DecodedType::kStatus;
      ok = true;
      break;
    case MessageKind::kTrajectory:
      if (!finish_unpack(unpack(p, n, &out->trajectory))) return false;
      if (out->trajectory.vehicle_index != vehicle) {  // the id and the payload disagree
        drops_.add(DropReason::kMalformed);
        return false;
      }
      reassembler_.commit();
      if (!fresh(&pv.last_traj, &pv.have_traj, out->trajectory.stamp, now_us)) return false;
      out->type = DecodedType::kTrajectory;
      ok = true;
      break;
    case MessageKind::kMissionUpload:
      ok = finish_unpack(unpack(p, n, &out->upload));
      out->type = DecodedType::kMissionUpload;
      break;
    case MessageKind::kMissionAck:
      ok = finish_unpack(unpack(p, n, &out->ack));
      out->type = DecodedType::kMissionAck;
      break;
    case MessageKind::kCount:
      break;
  }
  // The commands and the mission messages carry no stamp: decodable is received.
  if (ok && (kind == MessageKind::kLeaderReference || kind == MessageKind::kModeCommand ||
             kind == MessageKind::kParameterCommand || kind == MessageKind::kMissionUpload ||
             kind == MessageKind::kMissionAck)) {
    reassembler_.commit();
  }
  if (ok) ++accepted_;
  return ok;
}

}  // namespace auv::can
