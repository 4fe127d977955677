// SIL over CAN: the fleet loop (sim_host/runner/fleet_loop.hpp) with a CAN transport. The
// simulator is one participant of the bus: it publishes each vehicle's navigation frames,
// sends a TimeSync frame with the step flag at every control instant and waits for every
// vehicle's force command. The firmware (VehicleApp under firmware/app/lockstep_driver.hpp)
// runs either in this process on an in-memory bus (run_can_sil_inprocess) or as N separate
// auv_fw processes on SocketCAN or the userspace hub (run_can_sil on an opened HAL bus). Both
// configure each firmware from the vehicle file of the scenario (vehicle_file.hpp), the file a
// real vehicle reads from /etc/auv-fw/.
//
// The loop, the noise streams and the order of events are run_sil()'s own; every value crosses
// the bus as IEEE binary64, so a lockstep run over CAN equals the in-process run_sil() bit for
// bit (tests/unit/test_can_sil.cpp checks it).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "firmware/protocol/transfer.hpp"
#include "hal/linux/candump_log.hpp"
#include "hal/linux/hub_bus.hpp"
#include "hal/linux/socketcan_bus.hpp"
#include "sim_host/faults/fault_plan.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

class FirmwareProcesses;

struct CanSilOptions {
  can::FrameMode frame_mode = can::FrameMode::kFd;
  std::string log_path;             // candump -l log of every frame on the bus ("" = none)
  std::string log_iface = "vcan0";  // interface name written in the log
  double step_timeout_s = 10.0;     // wall-clock wait for the force commands of one step
  double hello_timeout_s = 10.0;    // wall-clock wait for every firmware to announce itself
  bool wait_for_hello = true;       // multi-process: wait for each vehicle's first status
  bool progress = false;
  // Fault injection (tests): return true to withhold vehicle i's navigation sample at t.
  std::function<bool(std::size_t vehicle, double t)> drop_nav;
  // Fault injection (tests): alters the scenario's mission upload before it is sent (e.g. a
  // flipped bit, which every vehicle must refuse).
  std::function<void(std::vector<MissionUploadPart>*)> alter_upload;
  // Raw frames the simulator puts on the bus at a given time (before that instant's
  // navigation frames), e.g. a malformed frame to show that the firmware drops it.
  std::vector<std::pair<double, can::CanFrame>> inject;
  // Multi-process: the firmware processes, if the simulator owns them (auv_can_sil
  // --spawn-firmware). Needed for node faults and to kill a firmware that hangs; without it a
  // firmware that stops answering is declared dead but cannot be killed.
  FirmwareProcesses* processes = nullptr;
  bool log_nodes = false;  // print every node event on stderr as it happens
};

// A node event of a CAN SIL run: a node fault applied, or a firmware found dead.
struct NodeEvent {
  double t = 0;         // mission time (s)
  std::size_t vehicle;  // 0-based
  std::string what;     // e.g. "stopped (node_stop)", "killed by the watchdog"
};

struct NodeCounts {
  std::uint64_t stops = 0, resumes = 0, kills = 0, watchdog_kills = 0, restarts = 0;
  std::uint64_t deaths = 0;           // firmware found dead or hung outside any node fault
  std::uint64_t missed_commands = 0;  // (step, vehicle) without a force command: zero force
};

struct CanSilResult {
  RunLog log;
  // status[k][i]: the ControllerStatus vehicle i sent at control step k (mode, counters).
  std::vector<std::vector<ControllerStatusMsg>> status;
  std::uint64_t frames_sent = 0, frames_received = 0;
  can::DropCounters sim_drops;  // what the simulator's own decoder dropped
  hal::BusStats bus;            // the simulator's bus backend (rx_overflow: frames lost)
  FaultCounts faults;           // what the scenario's [[faults]] did
  // node[k][i]: vehicle i's firmware at control step k (NodeState; 3 = found dead). Its
  // status[k][i] is recorded only while it runs.
  std::vector<std::vector<std::uint8_t>> node;
  std::vector<NodeEvent> node_events;
  NodeCounts nodes;
};

inline constexpr std::uint8_t kNodeDead = 3;  // CanSilResult::node: died outside a node fault

// AppConfig of vehicle i from the scenario, as its firmware reads it from the vehicle file the
// simulator writes for it (vehicle_file.hpp): the same ControllerConfig as run_sil().
AppConfig app_config(const Scenario& s, std::size_t i, can::FrameMode mode);

// Multi-process (or any external firmware): the simulator on an opened HAL bus.
template <class Bus>
CanSilResult run_can_sil(const Scenario& s, Bus& bus, const CanSilOptions& options);
extern template CanSilResult run_can_sil(const Scenario&, hal::SocketCanBus&, const CanSilOptions&);
extern template CanSilResult run_can_sil(const Scenario&, hal::HubBus&, const CanSilOptions&);

// Everything in this process on an in-memory bus: N VehicleApps and the simulator.
// drop_frame (optional) may withhold a frame sent by a vehicle (e.g. to silence a neighbour).
struct InProcessHooks {
  std::function<bool(std::size_t vehicle, const can::CanFrame& f, double t)> drop_frame;
  std::vector<VehicleApp>* apps_out = nullptr;  // if set, receives the apps after the run
};
CanSilResult run_can_sil_inprocess(const Scenario& s, const CanSilOptions& options,
                                   const InProcessHooks& hooks = {});

}  // namespace auv::sim
