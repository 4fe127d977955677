// In-memory CAN bus: one broadcast medium with a fixed number of ports, each with a fixed
// receive ring. Heap-free (usable inside NoHeapScope and on the target), single-threaded.
// A frame sent on one port is delivered, in send order, to every other port whose filters
// pass it, stamped with the bus's time (set by the owner, e.g. the SIL's lockstep clock).
// A full receive ring drops the frame for that port and counts it as an overflow, like a CAN
// controller; the sender is not blocked (CAN has no end-to-end flow control).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/bus_contract.hpp"

namespace auv::hal {

template <std::size_t Ports, std::size_t Depth>
class MemBus {
 public:
  class Port {
   public:
    SendResult send(const can::CanFrame& f, std::uint64_t /*deadline_us*/) {
      return bus_->deliver(index_, f);
    }
    RecvResult receive(can::CanFrame* f, std::uint64_t /*deadline_us*/) {
      if (count_ == 0) return RecvResult::kTimeout;
      *f = ring_[head_];
      head_ = (head_ + 1) % Depth;
      --count_;
      ++stats_.rx;
      return RecvResult::kFrame;
    }
    bool set_filters(const CanFilter* filters, std::size_t n) {
      if (n > filters_.size()) return false;
      for (std::size_t k = 0; k < n; ++k) filters_[k] = filters[k];
      filter_count_ = n;
      return true;
    }
    BusStats stats() const { return stats_; }
    std::size_t pending() const { return count_; }

   private:
    friend class MemBus;
    bool push(const can::CanFrame& f) {
      if (!passes(filters_.data(), filter_count_, f.id)) return true;
      if (count_ == Depth) {
        ++stats_.rx_overflow;
        return false;
      }
      ring_[(head_ + count_) % Depth] = f;
      ++count_;
      return true;
    }
    MemBus* bus_ = nullptr;
    std::size_t index_ = 0;
    std::array<can::CanFrame, Depth> ring_{};
    std::size_t head_ = 0, count_ = 0;
    std::array<CanFilter, 8> filters_{};
    std::size_t filter_count_ = 0;
    BusStats stats_{};
  };

  MemBus() {
    for (std::size_t k = 0; k < Ports; ++k) {
      ports_[k].bus_ = this;
      ports_[k].index_ = k;
    }
  }
  MemBus(const MemBus&) = delete;
  MemBus& operator=(const MemBus&) = delete;

  Port& port(std::size_t k) { return ports_[k]; }
  void set_time(std::uint64_t t_us) { now_us_ = t_us; }

 private:
  SendResult deliver(std::size_t from, const can::CanFrame& f) {
    can::CanFrame g = f;
    g.stamp_us = now_us_;
    if (g.fd ? !can::valid_fd_length(g.len) : g.len > can::kClassicMaxLen) {
      ++ports_[from].stats_.tx_error;
      return SendResult::kError;
    }
    for (std::size_t k = 0; k < Ports; ++k) {
      if (k != from) ports_[k].push(g);
    }
    ++ports_[from].stats_.tx;
    return SendResult::kSent;
  }
  static_assert(is_can_bus_v<Port>, "MemBus::Port must meet the HAL bus contract");
  std::array<Port, Ports> ports_{};
  std::uint64_t now_us_ = 0;
};

}  // namespace auv::hal
