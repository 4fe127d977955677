#include "firmware/formation/formation.hpp"

#include <cmath>

namespace auv {

Status neighbours_of(const FormationGraph& g, std::uint8_t i, NeighbourSet* out) {
  if (out == nullptr || g.vehicle_count == 0 || g.vehicle_count > kMaxVehicles ||
      i >= g.vehicle_count) {
    return Status::kInvalidArgument;
  }
  NeighbourSet s;
  for (std::uint8_t j = 0; j < g.vehicle_count; ++j) {
    const real_t a = g.adjacency[i][j];
    if (!std::isfinite(a) || a < R(0)) return Status::kInvalidArgument;
    if (a == R(0)) continue;
    if (j == i) return Status::kInvalidArgument;
    if (s.count >= kMaxNeighbours) return Status::kCapacity;
    s.index[s.count] = j;
    s.weight[s.count] = a;
    s.relative[s.count] = g.offset[i] - g.offset[j];
    ++s.count;
  }
  *out = s;
  return Status::kOk;
}

}  // namespace auv
