// The scenario's mission as the mission computer sends it: the route of [path] (waypoints,
// turn shape, time law, depth profile) and the formation changes, as one mission image
// (firmware/mission/mission_image.hpp) cut into MissionUpload parts for every vehicle. The SIL
// transports deliver it before the first step, so a scenario's mission reaches the firmware by
// the message path a real one takes, and the vehicles are configured without it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "firmware/control/controller_config.hpp"
#include "firmware/mission/mission_image.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

inline constexpr std::uint16_t kScenarioMissionId = 1;

// True if the scenario has a mission to upload (a [path]); *out: that mission, effective at
// once (0), for the whole fleet.
bool scenario_mission(const Scenario& s, Mission* out);

// The upload of the scenario's mission to every vehicle (empty without a [path]). Throws
// std::runtime_error if the mission does not fit an image.
std::vector<MissionUploadPart> scenario_upload(const Scenario& s);

// Vehicle i's configuration before the upload: the scenario's, with the mission taken out (the
// paper's helix as the path in force until the first step, no formation changes) when the
// scenario has one to upload.
ControllerConfig boot_config(const Scenario& s, ControllerConfig c);

// What a refusal says: "vehicle 3 refused the scenario's mission: path refused (detail 4: ...)".
std::string refusal_text(std::size_t vehicle, const MissionAck& ack);

}  // namespace auv::sim
