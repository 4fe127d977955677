// What one MPC step of either scheme, (a) hierarchical or (b) conventional DLMPC, reads: the
// vehicle's navigation state, the observer's disturbance estimate and the neighbours' last
// broadcast plans (owned by the FormationController; the MPC only reads them).
#pragma once

#include <array>

#include "firmware/core/config.hpp"
#include "firmware/msg/messages.hpp"

namespace auv {

struct MpcInput {
  time_us t = 0;
  Vec5 eta = Vec5::Zero();
  Vec5 nu = Vec5::Zero();
  Vec5 tau_d_hat = Vec5::Zero();
  const std::array<TrajectoryBroadcast, kMaxNeighbours>* neighbour_plan = nullptr;
  const std::array<bool, kMaxNeighbours>* have_neighbour_plan = nullptr;
};

}  // namespace auv
