// The vehicle configuration the Cortex-M7 replay image runs: AUV 1 of the paper scenario with
// scheme (a) (FFTESO + hierarchical DLMPC) and its retuned weights, i.e. what the host SIL
// builds from sim_host/scenarios/paper.toml with scheme = "hierarchical_dlmpc". The replay
// recorder (sim_host/tools/record_replay) proves the equality: it replays the recorded frames
// into a host VehicleApp initialised from this function and requires the SIL's commands bit for
// bit. (On a vehicle the configuration comes over the same parameter path as on Linux.)
#pragma once

#include "firmware/app/vehicle_app.hpp"

namespace auv::baremetal {

// kOk, or the status of the built-in configuration that failed. *out must be a
// default-constructed AppConfig (it is filled in place, not copied, to keep the stack small).
Status replay_app_config(AppConfig* out);

}  // namespace auv::baremetal
