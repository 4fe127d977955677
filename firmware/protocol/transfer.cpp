#include "firmware/protocol/transfer.hpp"

#include <cstring>

#include "firmware/protocol/crc16.hpp"

namespace auv::can {

std::size_t make_frames(std::uint16_t id, std::uint8_t transfer_id, FrameMode mode,
                        const std::uint8_t* payload, std::size_t n, CanFrame* frames,
                        std::size_t max_frames) {
  const std::size_t mtu = max_frame_len(mode);
  const std::size_t cap = mtu - 1;  // data bytes per frame besides the tail byte
  const std::uint8_t tid = static_cast<std::uint8_t>(transfer_id & kTransferIdMask);
  const bool fd = mode == FrameMode::kFd;
  if (max_frames == 0 || n > kMaxPayloadBytes) return 0;

  if (n <= cap) {  // single-frame transfer: no CRC (the CAN CRC covers it)
    CanFrame& f = frames[0];
    f = CanFrame{};
    f.id = id;
    f.fd = fd;
    f.brs = fd;
    const std::size_t len = fd ? round_up_fd_length(n + 1) : n + 1;
    if (n > 0) std::memcpy(f.data.data(), payload, n);
    f.data[len - 1] = static_cast<std::uint8_t>(kTailStart | kTailEnd | kTailToggle | tid);
    f.len = static_cast<std::uint8_t>(len);
    return 1;
  }

  const std::size_t stream = n + 2;  // payload + CRC
  const std::size_t count = (stream + cap - 1) / cap;
  if (count > max_frames) return 0;
  const std::size_t last_len = stream - (count - 1) * cap;
  const std::size_t pad = fd ? round_up_fd_length(last_len + 1) - (last_len + 1) : 0;
  std::uint16_t crc = crc16(payload, n);
  for (std::size_t p = 0; p < pad; ++p) crc = crc16_add(crc, 0);
  // The byte stream is payload | padding | crc_hi | crc_lo; padding only occurs when the last
  // frame holds more than 7 bytes, so the CRC is never split around it.
  const std::size_t total = n + pad + 2;
  auto byte_at = [&](std::size_t i) -> std::uint8_t {
    if (i < n) return payload[i];
    if (i < n + pad) return 0;
    return i == n + pad ? static_cast<std::uint8_t>(crc >> 8) : static_cast<std::uint8_t>(crc);
  };
  bool toggle = true;
  std::size_t pos = 0;
  for (std::size_t k = 0; k < count; ++k) {
    CanFrame& f = frames[k];
    f = CanFrame{};
    f.id = id;
    f.fd = fd;
    f.brs = fd;
    const std::size_t chunk = (k + 1 < count) ? cap : total - pos;
    for (std::size_t b = 0; b < chunk; ++b) f.data[b] = byte_at(pos + b);
    pos += chunk;
    std::uint8_t tail = tid;
    if (k == 0) tail = static_cast<std::uint8_t>(tail | kTailStart);
    if (k + 1 == count) tail = static_cast<std::uint8_t>(tail | kTailEnd);
    if (toggle) tail = static_cast<std::uint8_t>(tail | kTailToggle);
    f.data[chunk] = tail;
    f.len = static_cast<std::uint8_t>(chunk + 1);
    toggle = !toggle;
  }
  return count;
}

template <std::size_t L, std::size_t S>
void BasicReassembler<L, S>::reset() {
  for (Session& s : sessions_) {
    s.used = false;
    s.in_progress = false;
    s.have_last = false;
    s.ignoring = false;
  }
  completed_ = nullptr;
  payload_ = nullptr;
  payload_size_ = 0;
  abandoned_ = 0;
}

template <std::size_t L, std::size_t S>
void BasicReassembler<L, S>::commit() {
  if (completed_ == nullptr) return;
  completed_->have_last = true;
  completed_->last_transfer_id = completed_tid_;
  completed_ = nullptr;
}

template <std::size_t L, std::size_t S>
typename BasicReassembler<L, S>::Session* BasicReassembler<L, S>::session_for(
    std::uint16_t id, std::uint64_t now_us) {
  // A message without a repeated group fits a small session; unknown ids are treated as large.
  MessageKind kind{};
  std::uint8_t vehicle = 0;
  const bool small =
      S > 0 && classify_id(id, &kind, &vehicle) && message_def(kind).group == nullptr;
  for (Session& s : sessions_) {
    if (s.used && s.id == id) return &s;
  }
  // Small ids: the small pool first, then the large one; large ids: the large pool only.
  Session* free_slot = nullptr;
  Session* oldest_idle = nullptr;
  const std::size_t first = small ? L : 0;
  for (std::size_t n = 0; n < (small ? L + S : L); ++n) {
    Session& s = sessions_[(first + n) % (L + S)];
    if (!s.used) {
      if (free_slot == nullptr) free_slot = &s;
    } else if (now_us - s.last_us > kTimeoutUs &&
               (oldest_idle == nullptr || s.last_us < oldest_idle->last_us)) {
      oldest_idle = &s;
    }
  }
  Session* s = free_slot != nullptr ? free_slot : oldest_idle;
  if (s == nullptr) return nullptr;
  s->used = true;
  s->in_progress = false;
  s->have_last = false;
  s->ignoring = false;
  s->id = id;
  s->last_us = now_us;
  return s;
}

template <std::size_t L, std::size_t S>
typename BasicReassembler<L, S>::Result BasicReassembler<L, S>::accept(const CanFrame& f,
                                                                       std::uint64_t now_us,
                                                                       DropReason* reason) {
  auto drop = [&](DropReason r) {
    *reason = r;
    return Result::kDropped;
  };
  completed_ = nullptr;  // a transfer not committed before the next frame stays unrecorded
  if (f.extended || f.id > 0x7FF) return drop(DropReason::kMalformed);
  if (f.len == 0 || f.len > kFdMaxLen) return drop(DropReason::kMalformed);
  if (f.fd ? !valid_fd_length(f.len) : f.len > kClassicMaxLen) return drop(DropReason::kMalformed);

  const std::uint8_t tail = f.data[f.len - 1];
  const bool start = (tail & kTailStart) != 0;
  const bool end = (tail & kTailEnd) != 0;
  const bool toggle = (tail & kTailToggle) != 0;
  const std::uint8_t tid = static_cast<std::uint8_t>(tail & kTransferIdMask);
  const std::size_t data_len = f.len - 1u;

  Session* s = session_for(static_cast<std::uint16_t>(f.id), now_us);
  if (s == nullptr) return drop(DropReason::kNoSession);

  if (start) {
    if (!toggle) return drop(DropReason::kMalformed);  // the first frame's toggle is 1
    const bool repeat =
        s->have_last && tid == s->last_transfer_id && now_us - s->last_us <= kTimeoutUs;
    // The start frame again, right after itself (a frame repeated on the bus, as a CAN
    // retransmission after a lost acknowledgement repeats it): the transfer goes on.
    if (s->in_progress && tid == s->transfer_id && !s->next_toggle && !end && s->size == data_len &&
        std::memcmp(buffer(s), f.data.data(), data_len) == 0 &&
        now_us - s->start_us <= kTimeoutUs) {
      s->last_us = now_us;
      return drop(DropReason::kDuplicate);
    }
    if (s->in_progress) {
      // A new start before the previous transfer ended: that transfer is lost.
      s->in_progress = false;
      ++abandoned_;
    }
    s->last_us = now_us;
    if (repeat) {
      s->ignoring = !end;
      return drop(DropReason::kDuplicate);
    }
    s->ignoring = false;
    if (end) {  // single-frame transfer
      if (data_len > capacity(s)) return drop(DropReason::kOverflow);
      completed_ = s;
      completed_tid_ = tid;
      std::memcpy(buffer(s), f.data.data(), data_len);
      payload_ = buffer(s);
      payload_size_ = data_len;
      return Result::kComplete;
    }
    s->in_progress = true;
    s->transfer_id = tid;
    s->start_us = now_us;
    s->next_toggle = false;
    std::memcpy(buffer(s), f.data.data(), data_len);
    s->size = static_cast<std::uint16_t>(data_len);
    return Result::kInProgress;
  }

  // Continuation frame.
  if (s->ignoring && tid == s->last_transfer_id) {
    s->last_us = now_us;
    if (end) s->ignoring = false;
    return drop(DropReason::kDuplicate);
  }
  // A continuation frame of the transfer just received (its end frame repeated on the bus) is
  // a duplicate; of any other transfer, out of order.
  if (!s->in_progress && s->have_last && tid == s->last_transfer_id &&
      now_us - s->last_us <= kTimeoutUs) {
    return drop(DropReason::kDuplicate);
  }
  if (!s->in_progress || tid != s->transfer_id) return drop(DropReason::kReordered);
  if (now_us - s->start_us > kTimeoutUs) {
    s->in_progress = false;
    return drop(DropReason::kStale);
  }
  // With one toggle bit a frame whose toggle equals the previous one is a repeat of it (or a
  // frame from further on, which then also fails the CRC): drop the frame, keep the transfer.
  if (toggle != s->next_toggle) return drop(DropReason::kDuplicate);
  if (s->size + data_len > capacity(s)) {
    s->in_progress = false;
    return drop(DropReason::kOverflow);
  }
  std::memcpy(buffer(s) + s->size, f.data.data(), data_len);
  s->size = static_cast<std::uint16_t>(s->size + data_len);
  s->next_toggle = !s->next_toggle;
  s->last_us = now_us;
  if (!end) return Result::kInProgress;

  s->in_progress = false;
  if (s->size < 3) return drop(DropReason::kMalformed);
  if (crc16(buffer(s), s->size) != 0) return drop(DropReason::kCrc);  // CRC residue is 0
  completed_ = s;
  completed_tid_ = tid;
  payload_ = buffer(s);
  payload_size_ = s->size - 2u;
  return Result::kComplete;
}

template class BasicReassembler<GeneralReassembler::kLargeSessions,
                                GeneralReassembler::kSmallSessions>;
template class BasicReassembler<VehicleReassembler::kLargeSessions,
                                VehicleReassembler::kSmallSessions>;

}  // namespace auv::can
