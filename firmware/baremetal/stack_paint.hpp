// Stack high-water measurement: the reset handler fills the unused stack with a pattern
// (paint_stack); stack_high_water_bytes() finds the deepest word that no longer holds it.
#pragma once

#include <cstdint>

namespace auv::baremetal {

inline constexpr std::uint32_t kStackPaint = 0x5AC3A53Cu;

// Fills the stack below the caller's frame (leaving `keep` bytes under the current SP).
void paint_stack();
std::uint32_t stack_high_water_bytes();
std::uint32_t stack_reserved_bytes();

}  // namespace auv::baremetal
