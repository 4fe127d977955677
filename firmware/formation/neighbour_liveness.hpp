// Which neighbours' trajectory broadcasts are alive, judged by when they were RECEIVED (the
// receiver's clock), never by the sender's stamp: a neighbour whose clock runs ahead, or one
// that repeats an old plan, cannot look fresher than its frames' arrival says it is.
//
// Per neighbour slot k (the order of NeighbourSet):
//   kSilent   not heard since reset (not in the cost: there is no plan to track)
//   kFresh    heard within late_after of now
//   kLate     heard, older than late_after but not older than drop_after: the last broadcast
//             stays in the cost, extrapolated on the prediction grid by the time elapsed since
//             it was sent (neighbour_targets())
//   kDropped  older than drop_after: the caller removes it from the cost
//             (FormationController::drop_neighbour); a broadcast received later brings it back
//             (kFresh) without restart
// With every neighbour silent or dropped the vehicle tracks the virtual leader alone
// (leader_only()).
//
// The caller reports each received broadcast with heard(k, rx) and evaluates the links once per
// control step with update(t), which says which neighbours were dropped or rejoined at that
// call. No allocation, fixed bounds (kMaxNeighbours).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

enum class NeighbourLink : std::uint8_t { kSilent = 0, kFresh = 1, kLate = 2, kDropped = 3 };

class NeighbourLiveness {
 public:
  struct Changes {
    std::uint16_t dropped = 0;   // slots (bit k) dropped by this update
    std::uint16_t rejoined = 0;  // slots that were dropped and are fresh again
  };

  // count neighbour slots, all silent; late_after <= drop_after (else late_after is clamped).
  void reset(std::uint8_t count, time_us late_after, time_us drop_after) {
    count_ = count > kMaxNeighbours ? static_cast<std::uint8_t>(kMaxNeighbours) : count;
    drop_after_ = drop_after;
    late_after_ = late_after < drop_after ? late_after : drop_after;
    for (std::size_t k = 0; k < kMaxNeighbours; ++k) {
      link_[k] = NeighbourLink::kSilent;
      heard_[k] = false;
      last_rx_[k] = 0;
    }
    drops_ = rejoins_ = 0;
  }
  void set_drop_after(time_us drop_after) {
    drop_after_ = drop_after;
    if (late_after_ > drop_after_) late_after_ = drop_after_;
  }

  // A broadcast of slot k received at rx (the receiver's clock). Out-of-range k is ignored.
  void heard(std::uint8_t k, time_us rx) {
    if (k >= count_) return;
    if (!heard_[k] || rx > last_rx_[k]) last_rx_[k] = rx;
    heard_[k] = true;
  }

  // Re-evaluates every link at t.
  Changes update(time_us t) {
    Changes c;
    for (std::uint8_t k = 0; k < count_; ++k) {
      const NeighbourLink before = link_[k];
      NeighbourLink now = NeighbourLink::kSilent;
      if (heard_[k]) {
        const time_us age = t > last_rx_[k] ? t - last_rx_[k] : 0;
        now = age > drop_after_   ? NeighbourLink::kDropped
              : age > late_after_ ? NeighbourLink::kLate
                                  : NeighbourLink::kFresh;
      }
      const auto bit = static_cast<std::uint16_t>(1u << k);
      if (now == NeighbourLink::kDropped && before != NeighbourLink::kDropped) {
        c.dropped = static_cast<std::uint16_t>(c.dropped | bit);
        ++drops_;
      } else if (before == NeighbourLink::kDropped && now != NeighbourLink::kDropped) {
        c.rejoined = static_cast<std::uint16_t>(c.rejoined | bit);
        ++rejoins_;
      }
      link_[k] = now;
    }
    return c;
  }

  NeighbourLink link(std::uint8_t k) const {
    return k < count_ ? link_[k] : NeighbourLink::kSilent;
  }
  std::uint8_t count() const { return count_; }
  // Neighbours whose broadcast is in the cost (fresh or late).
  std::uint8_t in_cost() const {
    std::uint8_t n = 0;
    for (std::uint8_t k = 0; k < count_; ++k) {
      if (link_[k] == NeighbourLink::kFresh || link_[k] == NeighbourLink::kLate) ++n;
    }
    return n;
  }
  // Slots (bit k) in the given state.
  std::uint16_t mask(NeighbourLink state) const {
    std::uint16_t m = 0;
    for (std::uint8_t k = 0; k < count_; ++k) {
      if (link_[k] == state) m = static_cast<std::uint16_t>(m | (1u << k));
    }
    return m;
  }
  // A vehicle with neighbours of which none is in the cost: leader-only tracking.
  bool leader_only() const { return count_ > 0 && in_cost() == 0; }
  std::uint32_t drops() const { return drops_; }
  std::uint32_t rejoins() const { return rejoins_; }
  time_us drop_after() const { return drop_after_; }

 private:
  std::uint8_t count_ = 0;
  time_us late_after_ = 0;
  time_us drop_after_ = 0;
  std::array<NeighbourLink, kMaxNeighbours> link_{};
  std::array<bool, kMaxNeighbours> heard_{};
  std::array<time_us, kMaxNeighbours> last_rx_{};
  std::uint32_t drops_ = 0;
  std::uint32_t rejoins_ = 0;
};

}  // namespace auv
