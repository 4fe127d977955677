// The formation as data: offsets d_ir from the virtual leader's reference and the adjacency
// matrix A = [a_ij] (a_ij > 0: vehicle i receives vehicle j's broadcast). d_ij = d_ir - d_jr.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/config.hpp"
#include "firmware/core/status.hpp"

namespace auv {

struct FormationGraph {
  std::uint8_t vehicle_count = 0;
  std::array<Vec5, kMaxVehicles> offset{};                                 // d_ir
  std::array<std::array<real_t, kMaxVehicles>, kMaxVehicles> adjacency{};  // a_ij
};

// What one vehicle needs to know of the graph: its own slot and its in-neighbours.
struct NeighbourSet {
  std::uint8_t count = 0;
  std::array<std::uint8_t, kMaxNeighbours> index{};  // 0-based vehicle index j
  std::array<real_t, kMaxNeighbours> weight{};       // a_ij
  std::array<Vec5, kMaxNeighbours> relative{};       // d_ij = d_ir - d_jr
};

// Builds vehicle i's neighbour set. Fails with kCapacity if its in-degree exceeds
// kMaxNeighbours and with kInvalidArgument for a self-loop, a negative weight or i out of range.
Status neighbours_of(const FormationGraph& g, std::uint8_t i, NeighbourSet* out);

}  // namespace auv
