// Bare-metal CAN backend fed from a recording: the receive side reads frames from a packed,
// read-only byte table (in flash on the target), the send side hands every frame to a sink the
// harness installs. It implements the same interface a register-level FDCAN driver does
// (hal/can_bus.hpp), so the vehicle program above it is the one that runs on a real bus; the
// emulator test (firmware/baremetal) drives it with the paper scenario's frames.
//
// Table format (little endian), a sequence of records:
//   0x80 t[4]                    time mark: the frames that follow arrive at t (microseconds)
//   flags id[2] len data[len]    one frame; flags bit 0 = CAN FD, bit 1 = bit-rate switch
// next_instant() moves past a time mark; receive() returns the frames up to the next mark and
// then kTimeout, like a controller whose FIFO is empty until the next instant.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_bus.hpp"

namespace auv::hal {

inline constexpr std::uint8_t kReplayTimeMark = 0x80;
inline constexpr std::uint8_t kReplayFd = 0x01;
inline constexpr std::uint8_t kReplayBrs = 0x02;

class ReplayCanBus {
 public:
  using Sink = void (*)(void* ctx, const can::CanFrame& f);

  ReplayCanBus(const std::uint8_t* table, std::size_t size) : table_(table), size_(size) {}

  void set_sink(Sink sink, void* ctx) {
    sink_ = sink;
    sink_ctx_ = ctx;
  }

  // Moves to the next instant of the recording; false at its end (or on a malformed table,
  // counted as a receive error).
  bool next_instant(std::uint64_t* t_us) {
    while (pos_ < size_ && table_[pos_] != kReplayTimeMark) {
      can::CanFrame skipped;
      if (!parse(&skipped)) return false;
    }
    if (pos_ + 5 > size_) return false;
    now_us_ = static_cast<std::uint64_t>(table_[pos_ + 1]) |
              static_cast<std::uint64_t>(table_[pos_ + 2]) << 8 |
              static_cast<std::uint64_t>(table_[pos_ + 3]) << 16 |
              static_cast<std::uint64_t>(table_[pos_ + 4]) << 24;
    pos_ += 5;
    *t_us = now_us_;
    return true;
  }

  RecvResult receive(can::CanFrame* f, std::uint64_t /*deadline_us*/) {
    // Bounded: every record consumed advances pos_ by at least 4 bytes.
    while (pos_ < size_ && table_[pos_] != kReplayTimeMark) {
      if (!parse(f)) return RecvResult::kError;
      if (!passes(filters_, filter_count_, f->id)) continue;
      ++stats_.rx;
      return RecvResult::kFrame;
    }
    return RecvResult::kTimeout;
  }

  SendResult send(const can::CanFrame& f, std::uint64_t /*deadline_us*/) {
    if (f.fd ? !can::valid_fd_length(f.len) : f.len > can::kClassicMaxLen) {
      ++stats_.tx_error;
      return SendResult::kError;
    }
    if (sink_ != nullptr) sink_(sink_ctx_, f);
    ++stats_.tx;
    return SendResult::kSent;
  }

  bool set_filters(const CanFilter* filters, std::size_t n) {
    if (n > kMaxFilters) return false;
    for (std::size_t k = 0; k < n; ++k) filters_[k] = filters[k];
    filter_count_ = n;
    return true;
  }
  BusStats stats() const { return stats_; }
  std::uint64_t now_us() const { return now_us_; }

 private:
  static constexpr std::size_t kMaxFilters = 8;

  // One frame record at pos_; a record that does not fit the table ends the replay.
  bool parse(can::CanFrame* f) {
    if (pos_ + 4 > size_) return fail();
    const std::uint8_t flags = table_[pos_];
    const std::size_t len = table_[pos_ + 3];
    const bool fd = (flags & kReplayFd) != 0;
    if ((flags & ~(kReplayFd | kReplayBrs)) != 0 || pos_ + 4 + len > size_ ||
        (fd ? !can::valid_fd_length(len) : len > can::kClassicMaxLen)) {
      return fail();
    }
    f->id = static_cast<std::uint32_t>(table_[pos_ + 1]) |
            static_cast<std::uint32_t>(table_[pos_ + 2]) << 8;
    f->extended = false;
    f->fd = fd;
    f->brs = (flags & kReplayBrs) != 0;
    f->len = static_cast<std::uint8_t>(len);
    for (std::size_t k = 0; k < len; ++k) f->data[k] = table_[pos_ + 4 + k];
    f->stamp_us = now_us_;
    pos_ += 4 + len;
    return true;
  }
  bool fail() {
    ++stats_.rx_error;
    pos_ = size_;
    return false;
  }

  const std::uint8_t* table_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::uint64_t now_us_ = 0;
  Sink sink_ = nullptr;
  void* sink_ctx_ = nullptr;
  CanFilter filters_[kMaxFilters]{};
  std::size_t filter_count_ = 0;
  BusStats stats_{};
};

}  // namespace auv::hal
