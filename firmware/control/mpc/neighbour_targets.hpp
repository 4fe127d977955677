// Neighbours' broadcast trajectories resampled on our prediction grid: target_k = eta_j(t + k h)
// + d_ij, where eta_j is the last broadcast shifted by the samples elapsed since it was sent
// (the paper's "trajectories they broadcast last step"). Shared by the DLMPC problems of
// schemes (a) and (b).
//
// A broadcast is one step old when it arrives, so the last sample of our horizon lies past its
// end. Holding the neighbour's last pose there puts its target |eta_j'| h behind where the
// neighbour will be (5.5 cm on the paper's helix), the formation term pulls every plan back at
// the horizon's end and the fleet settles with a constant along-track lag that grows with the
// disturbance. Samples past the end are therefore extrapolated with the broadcast's last
// velocity and acceleration (second-order differences of its last three samples): exact for
// motion with constant acceleration, and on the helix wrong by |eta'''| h^3 ~ 1e-6 m per step
// extrapolated.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/math.hpp"
#include "firmware/formation/formation.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

// eta[n-1] + s d1 + s (s + 1) / 2 d2: Newton's backward-difference polynomial through the last
// (up to) three samples, evaluated s >= 1 samples past the end. Angle differences are wrapped.
inline Vec5 extrapolate_broadcast(const TrajectoryBroadcast& b, std::uint64_t s) {
  const std::size_t n = b.length;
  const Vec5& last = b.eta[n - 1];
  if (n < 2 || s == 0) return last;
  const Vec5 d1 = pose_error(last, b.eta[n - 2]);
  const real_t sr = static_cast<real_t>(s);
  Vec5 out = last + sr * d1;
  if (n >= 3) {
    const Vec5 d2 = d1 - pose_error(b.eta[n - 2], b.eta[n - 3]);
    out += (R(0.5) * sr * (sr + R(1))) * d2;
  }
  return out;
}

// Fills weight[] and target[][] for the neighbours that have a usable broadcast; returns their
// count. A broadcast from the future, with a zero period or no samples is ignored; one older
// than its own length is held at its extrapolated end rather than extrapolated further than the
// horizon (a stale plan is not evidence of motion).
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
    if (b.period == 0 || b.length == 0 || b.length > kMaxHorizon + 1 || b.stamp > t) continue;
    const std::uint64_t shift = (t - b.stamp + b.period / 2) / b.period;
    const std::uint8_t slot = count++;
    (*weight)[slot] = set.weight[j];
    for (int k = 0; k <= N; ++k) {
      const std::uint64_t idx = shift + static_cast<std::uint64_t>(k);
      Vec5 eta;
      if (idx < b.length) {
        eta = b.eta[idx];
      } else {
        std::uint64_t past = idx - (b.length - 1u);
        if (past > static_cast<std::uint64_t>(N)) past = static_cast<std::uint64_t>(N);
        eta = extrapolate_broadcast(b, past);
      }
      (*target)[slot][static_cast<std::size_t>(k)] = eta + set.relative[j];
    }
  }
  return count;
}

}  // namespace auv
