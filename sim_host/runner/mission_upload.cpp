#include "sim_host/runner/mission_upload.hpp"

#include <array>
#include <stdexcept>

#include "firmware/mission/mission_receiver.hpp"
#include "firmware/reference/helix.hpp"

namespace auv::sim {

bool scenario_mission(const Scenario& s, Mission* out) {
  if (!s.mission.has_path) return false;
  Mission m;
  m.id = kScenarioMissionId;
  m.effective = 0;
  m.fleet = static_cast<std::uint8_t>(s.vehicles.size());
  m.route = s.mission.route;
  const std::vector<FormationChangeSpec>& changes = s.mission.changes;
  m.change_count = static_cast<std::uint8_t>(changes.size());
  for (std::size_t k = 0; k < changes.size() && k < kMaxFormationChanges; ++k) {
    m.change[k].start = static_cast<real_t>(changes[k].time);
    m.change[k].duration = static_cast<real_t>(changes[k].duration);
    for (std::size_t v = 0; v < s.vehicles.size() && v < kMaxMissionFleet; ++v) {
      m.change[k].offset[v] = changes[k].offsets[v].cast<real_t>();
    }
  }
  *out = m;
  return true;
}

std::vector<MissionUploadPart> scenario_upload(const Scenario& s) {
  std::vector<MissionUploadPart> parts;
  Mission m;
  if (!scenario_mission(s, &m)) return parts;
  std::array<std::uint8_t, kMissionMaxBytes> image{};
  const std::size_t size = encode_mission(m, image.data(), image.size());
  if (size == 0) throw std::runtime_error("the scenario's mission does not fit a mission image");
  parts.resize(mission_part_count(size));
  for (std::size_t k = 0; k < parts.size(); ++k) {
    (void)make_mission_part(image.data(), size, m.id, kMissionTargetAll, k, &parts[k]);
  }
  return parts;
}

ControllerConfig boot_config(const Scenario& s, ControllerConfig c) {
  if (!s.mission.has_path) return c;
  c.reference = helix_path(helix_params_paper());  // never flown: the mission is due at once
  c.offset_changes.count = 0;  // no formation changes (the entries are not read)
  return c;
}

std::string refusal_text(std::size_t vehicle, const MissionAck& ack) {
  const auto reason = static_cast<MissionReason>(ack.reason);
  std::string what = "vehicle " + std::to_string(vehicle + 1) + " refused the scenario's mission " +
                     std::to_string(ack.mission_id) + ": " + to_string(reason);
  if (reason == MissionReason::kPath) {
    what += std::string(" (") + to_string(static_cast<PathStatus>(ack.detail)) + ")";
  } else if (reason == MissionReason::kSchedule) {
    what += std::string(" (") + to_string(static_cast<ScheduleStatus>(ack.detail)) + ")";
  }
  return what;
}

}  // namespace auv::sim
