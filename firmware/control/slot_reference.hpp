// The reference of this vehicle's slot, less its initial offset: the path's sample plus the
// change of the offset since t = 0 (formation changes in flight) and that change's velocity
// and acceleration. Callers add ControllerConfig::offset as before, so with no formation
// change this is reference_at() exactly.
#pragma once

#include "firmware/control/controller_config.hpp"
#include "firmware/formation/offset_schedule.hpp"
#include "firmware/reference/path.hpp"

namespace auv {

inline ReferenceSample slot_reference(const ControllerConfig& c, real_t t) {
  ReferenceSample r = reference_at(c.reference, t);
  if (c.offset_changes.count == 0) return r;
  const OffsetSample d = offset_at(c.offset_changes, c.offset, t);
  r.eta += d.d - c.offset;
  r.eta_dot += d.d_dot;
  r.eta_ddot += d.d_ddot;
  return r;
}

}  // namespace auv
