// Neighbours' broadcast trajectories resampled on our prediction grid: target_k = eta_j(t + k h)
// + d_ij, where eta_j is the last broadcast shifted by the samples elapsed since it was sent
// and held at its end (the paper's "trajectories they broadcast last step"). Shared by the
// DLMPC problems of schemes (a) and (b).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/formation/formation.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

// Fills weight[] and target[][] for the neighbours that have a usable broadcast; returns their
// count. A broadcast from the future or with a zero period is ignored.
template <int N>
std::uint8_t neighbour_targets(const NeighbourSet& set, time_us t,
                               const std::array<TrajectoryBroadcast, kMaxNeighbours>* plans,
                               const std::array<bool, kMaxNeighbours>* have,
                               std::array<real_t, kMaxNeighbours>* weight,
                               std::array<std::array<Vec5, N + 1>, kMaxNeighbours>* target) {
  std::uint8_t count = 0;
  if (plans == nullptr || have == nullptr) return 0;
  for (std::uint8_t j = 0; j < set.count; ++j) {
    if (!(*have)[j]) continue;
    const TrajectoryBroadcast& b = (*plans)[j];
    if (b.period == 0 || b.length == 0 || b.stamp > t) continue;
    const std::uint64_t shift = (t - b.stamp + b.period / 2) / b.period;
    const std::uint8_t slot = count++;
    (*weight)[slot] = set.weight[j];
    for (int k = 0; k <= N; ++k) {
      std::uint64_t idx = shift + static_cast<std::uint64_t>(k);
      if (idx >= b.length) idx = b.length - 1u;
      (*target)[slot][static_cast<std::size_t>(k)] = b.eta[idx] + set.relative[j];
    }
  }
  return count;
}

}  // namespace auv
