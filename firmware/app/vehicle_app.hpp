// The vehicle program: init + reactive inputs + a periodic step, over frames only.
//
//   on_frame(frame, now)   decode one received CAN frame (navigation, neighbours' trajectories,
//                          time sync, leader reference, mode and parameter commands)
//   step(t)                one control period at mission time t: choose the mode, run the
//                          controller, fill the outbox (trajectory, force command, status)
//   outbox()               frames to send now (the driver hands them to the HAL bus)
//
// The driver (firmware/app/app_driver.hpp with any HAL backend, firmware/linux/auv_fw, the
// in-process CAN SIL) owns the clock and the bus. In lockstep a TimeSync frame with the step
// flag requests the step (take_step_request()); free-running drivers call step() every h.
//
// Modes and transitions (checked at every step, in this order):
//   commanded idle          -> kIdle      zero force, status only (start-up unless autostart)
//   commanded safe          -> kSafe      zero force until a run command
//   no navigation sample for nav_timeout      -> kSafe      (zero force; estimates reset)
//   the scheme's step fails                   -> kFallback  for this step; if the backstepping
//                                                 step fails too -> kSafe for this step
//   an MPC layer fails numerically            -> kFallback  for this step only: the controller
//                                                 applied its fallback laws, the scheme is
//                                                 tried again next step (no hold)
//   a command not finite or outside the box   -> kSafe      zero force sent instead, counted
//   otherwise                                 -> kRun
// Leaving kSafe or kFallback for a less degraded mode needs its condition to have held for
// recovery_hold (hysteresis); entering a more degraded mode is immediate.
//
// A neighbour is not a mode: its link is judged by RECEIVE time (NeighbourLiveness). Late by
// more than 1.5 control periods, its last broadcast stays in the cost, extrapolated by the time
// elapsed since it was sent; silent for neighbour_timeout, it is dropped from the cost (the
// mode stays run, the status reports it in neighbours_lost); with no neighbour left the vehicle
// tracks the virtual leader alone. Its next broadcast brings it back, without restart.
//
// Inputs are checked before use: a navigation pose that stands still at a non-zero velocity is
// a frozen sensor and refused (so the navigation times out to safe); stamps may lead the receive
// time by at most max_stamp_lead (the decoder refuses the rest), navigation counts as fresh by
// min(stamp, receive time + max_stamp_lead), TimeSyncs (clock and end of run) come only from the
// configured time master, a leader reference is validated (validate(HelixParams)) and a refused one
// leaves the last good one in force.
//
// Missions (MissionUpload, firmware/mission/mission_receiver.hpp): parts are assembled as they
// arrive; a complete upload is answered at once with a MissionAck (in the outbox, which a
// driver sends after the frame; the lockstep driver does), accepted missions are swapped into
// the controller at the first step at or after their effective time (answered again, active),
// a refused one leaves the mission in force as it is.
//
// Neighbours' trajectories are applied to the controller just before a step, and only those
// stamped before the step time: a plan broadcast at this same instant (a faster neighbour in
// a multi-process run) waits for the next step, exactly as in the in-process SIL.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/app/perf_counter.hpp"
#include "firmware/control/formation_controller.hpp"
#include "firmware/formation/neighbour_liveness.hpp"
#include "firmware/mission/mission_receiver.hpp"
#include "firmware/msg/vehicle_messages.hpp"
#include "firmware/protocol/bus_codec.hpp"

namespace auv {

struct AppConfig {
  ControllerConfig controller{};
  can::FrameMode frame_mode = can::FrameMode::kFd;
  time_us nav_timeout = 100000;        // 5 navigation periods at 50 Hz
  time_us neighbour_timeout = 500000;  // 5 control periods
  time_us recovery_hold = 500000;
  bool autostart = true;  // start in run (else idle until a ModeCommand)
  // How far a received stamp may lead the receive time (0: one control period, what the
  // lockstep drivers need: their receive clock is the last step's time, the samples and the
  // TimeSync of the coming step are up to one period ahead of it).
  time_us max_stamp_lead = 0;
  // The node whose TimeSyncs set the mission clock and may end the run (kNodeMission: the
  // mission computer or simulator; node_of_vehicle(v) for a vehicle acting as fleet master).
  std::uint8_t time_master = kNodeMission;
  // Monotonic microsecond clock for the perf counters (nullptr: stage times read 0).
  std::uint64_t (*perf_clock)() = nullptr;
};

struct AppCounters {
  std::uint32_t nav_rx = 0;
  std::uint32_t nav_rejected = 0;  // decoded but refused by the controller (non-finite, singular)
  std::uint32_t nav_frozen = 0;    // refused: the pose stood still at a non-zero velocity
  std::uint32_t traj_rx = 0;
  std::uint32_t traj_rejected = 0;        // decoded but refused by the controller
  std::uint32_t commands_rx = 0;          // leader references, mode and parameter commands decoded
  std::uint32_t references_rejected = 0;  // leader references refused (the last good one stays)
  std::uint32_t steps = 0;
  std::uint32_t fallback_steps = 0;      // steps commanded by the fallback laws (either reason)
  std::uint32_t solver_fallbacks = 0;    // of those: an MPC layer failed numerically
  std::uint32_t nonfinite_commands = 0;  // commands not finite / outside the box: zero sent
  std::uint32_t safe_steps = 0;
  std::uint32_t deadline_misses = 0;
  std::uint32_t tx_timeouts = 0;
  std::uint32_t tx_errors = 0;
  std::uint32_t encode_failures = 0;
  std::uint32_t neighbour_drops = 0;    // neighbours dropped from the cost (link timed out)
  std::uint32_t neighbour_rejoins = 0;  // dropped neighbours heard again and back in the cost
  std::uint32_t leader_only_steps = 0;  // steps with neighbours configured but none in the cost
  MissionRxCounters mission{};          // mission upload parts and uploads, by fate
};

class VehicleApp {
 public:
  static constexpr std::size_t kOutboxFrames = can::kMaxFramesPerTransfer + 32;

  Status init(const AppConfig& config);

  void on_frame(const can::CanFrame& f, time_us now);
  // A message its decoder already accepted, received at `now`: what on_frame does after
  // decoding, for a driver that hands the vehicle decoded messages without a bus (the in-process
  // SIL, which also applies the decoder's acceptance rules itself).
  void on_message(const can::Decoded& m, time_us now) {
    if (ready_) apply(m, now);
  }
  // Lockstep: true once per TimeSync with the step flag, with its time.
  bool take_step_request(time_us* t);
  // True once a TimeSync with the end flag arrived (lockstep drivers exit).
  bool end_requested() const { return end_requested_; }
  // Free-running drivers: the latest mission time from a TimeSync (true once per frame).
  bool take_sync(time_us* t);
  void step(time_us t) {
    prepare_step(t);
    finish_step(t);
  }
  // step() in its two halves, for a driver that looks at the controller in between (the
  // in-process SIL's hooks): the inputs due at t (a mission swap, the neighbours' plans and
  // links), then the mode, the controller's step and the outbox.
  void prepare_step(time_us t);
  void finish_step(time_us t);

  const can::CanFrame* outbox() const { return outbox_.data(); }
  std::size_t outbox_size() const { return outbox_count_; }
  // Frames queued by on_frame (mission answers) stay in the outbox through the next step until
  // the driver sends them.
  void clear_outbox() {
    outbox_count_ = 0;
    held_frames_ = 0;
  }

  // The driver reports a missed period (woke up late) or a failed send.
  void note_deadline_miss() { ++counters_.deadline_misses; }
  void note_send_timeout() { ++counters_.tx_timeouts; }
  void note_send_error() { ++counters_.tx_errors; }
  // A reduced compute budget for the MPC layers (FormationController::set_solver_caps).
  void set_solver_caps(std::uint16_t caps) { primary_.set_solver_caps(caps); }

  VehicleMode mode() const { return mode_; }
  const AppCounters& counters() const { return counters_; }
  const FormationController& controller() const { return primary_; }
  const can::Decoder& decoder() const { return decoder_; }
  const ControlOutput& last_output() const { return last_; }
  const PerfCounter& decode_perf() const { return decode_perf_; }
  const PerfCounter& control_perf() const { return control_perf_; }
  const PerfCounter& publish_perf() const { return publish_perf_; }
  const AppConfig& config() const { return config_; }
  const NeighbourLiveness& neighbour_links() const { return liveness_; }
  const MissionReceiver& missions() const { return mission_rx_; }
  // Bit k: neighbour slot k timed out and is out of the cost (the status field).
  std::uint8_t neighbours_lost() const;

 private:
  std::uint64_t perf_now() const { return config_.perf_clock ? config_.perf_clock() : 0; }
  void apply(const can::Decoded& m, time_us now);
  void apply_neighbour_plans(time_us t);
  void update_neighbour_links(time_us t);
  bool nav_fresh(time_us t) const;
  bool nav_frozen(const NavSolution& n) const;
  bool command_ok(const Vec5& tau) const;
  void apply_leader_reference(const HelixParams& helix);
  void apply_mission_part(const MissionUploadPart& p);
  void swap_in_due_mission(time_us t);
  void send_ack(const MissionAck& a);
  VehicleMode choose_mode(time_us t);
  void publish(time_us t, bool with_plan);
  void push_frames(std::size_t n);

  AppConfig config_{};
  bool ready_ = false;
  FormationController primary_{};  // the configured scheme and, inside it, the fallback laws
  can::Encoder encoder_{};
  can::Decoder decoder_{};
  can::Decoded scratch_{};

  VehicleMode commanded_ = VehicleMode::kIdle;
  VehicleMode mode_ = VehicleMode::kIdle;
  time_us start_time_ = 0;
  bool started_ = false;
  bool have_nav_ = false;
  time_us last_nav_ = 0;           // stamp of the last accepted navigation sample
  time_us last_nav_rx_ = 0;        // its receive time
  NavSolution last_nav_sample_{};  // the sample itself (frozen-sensor check)
  bool have_nav_sample_ = false;
  time_us stamp_lead_ = 0;     // max_stamp_lead in force
  time_us healthy_since_ = 0;  // conditions for kRun continuously true since
  time_us nav_ok_since_ = 0;   // navigation continuously fresh since
  bool step_requested_ = false;
  time_us step_time_ = 0;
  bool end_requested_ = false;
  bool sync_pending_ = false;
  time_us sync_time_ = 0;
  std::uint64_t step_begin_ = 0;  // perf clock at prepare_step

  // Per neighbour: the last two plans received (the newer may be from this very instant).
  struct NeighbourPlans {
    std::array<TrajectoryBroadcast, 2> plan{};
    std::array<bool, 2> have{};
    time_us delivered_stamp = 0;
    bool delivered = false;
  };
  std::array<NeighbourPlans, kMaxNeighbours> neighbours_{};
  NeighbourLiveness liveness_{};

  ControlOutput last_{};
  Status last_status_ = Status::kNotReady;
  AppCounters counters_{};
  PerfCounter decode_perf_{}, control_perf_{}, publish_perf_{};
  MissionReceiver mission_rx_{};
  std::array<can::CanFrame, kOutboxFrames> outbox_{};
  std::size_t outbox_count_ = 0;
  std::size_t held_frames_ = 0;  // outbox_[0, held_frames_): queued between steps
};

}  // namespace auv
