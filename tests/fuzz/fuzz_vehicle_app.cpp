// libFuzzer target: the vehicle program (VehicleApp) fed valid messages, i.e. whatever the
// protocol's encoder accepts, with fuzzer-chosen edge values: navigation samples stamped now,
// late or in the future, leader references, mode and parameter commands, neighbours' plans,
// time syncs; then lockstep control steps. Oracle, at every step:
//   - every ForceCommand the app sends is finite and inside the force box;
//   - while the inputs are fresh (a navigation sample stamped within the last 20 ms of its
//     receive time arrived within the nav timeout before the step, no parameter command
//     changed the timeouts), the step sends a ForceCommand.
// A failed oracle aborts (a finding). The scheme is chosen by the first input byte.
//
// Two targets are built from this file. fuzz_vehicle_app drives the message handling and the
// mode machine with the cheap schemes (backstepping, ASTASMC) for up to 20 steps per input;
// fuzz_vehicle_app_mpc (AUV_FUZZ_APP_MPC=1) starts in one of the two MPC schemes (hierarchical
// or conventional DLMPC) and runs up to 8 steps per input, since one MPC step under ASan costs
// about as much as a whole 40-step input of the cheap schemes. Mode commands may switch the
// scheme; in fuzz_vehicle_app a switch to an MPC scheme is mapped to the other cheap one. The app
// is one persistent object, re-initialised in place per input (as init() does on the vehicle).
//
// AUV_FUZZ_SKIP_KNOWN=1 stops generating the inputs of defects known and tracked
// separately (future stamps, a helix of zero radius or rate), so a long run can look past them.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

#ifndef AUV_SOURCE_DIR
#define AUV_SOURCE_DIR "."
#endif

namespace {

using namespace auv;

#ifndef AUV_FUZZ_APP_MPC
#define AUV_FUZZ_APP_MPC 0
#endif
#if AUV_FUZZ_APP_MPC
const char* const kSchemes[2] = {"hierarchical_dlmpc", "conventional_dlmpc"};
constexpr int kMaxSteps = 8;  // a few full MPC steps: enough to leave start-up and warm-start
#else
const char* const kSchemes[2] = {"backstepping", "astasmc"};
constexpr int kMaxSteps = 20;  // two seconds: nav timeout, safe, recovery_hold, run again
#endif

bool g_skip_known = false;
AppConfig g_config[2];  // per scheme, vehicle 1 of the paper scenario
VehicleApp* g_app = nullptr;

[[noreturn]] void finding(const char* what, int step) {
  std::fprintf(stderr, "vehicle app oracle: %s (step %d)\n", what, step);
  std::abort();
}

// An edge value for a quantity whose natural scale is `scale`.
real_t edge(FuzzedDataProvider& in, double scale) {
  static const double kFactors[] = {0.0,  1.0,   -1.0, 0.5,  -0.5, 1e-6, -1e-6,
                                    10.0, -10.0, 1e3,  -1e3, 1e6,  -1e6};
  const std::uint8_t k = in.ConsumeIntegral<std::uint8_t>();
  constexpr std::size_t kN = sizeof kFactors / sizeof kFactors[0];
  if (k < kN) return static_cast<real_t>(kFactors[k] * scale);
  if (k < 2 * kN)
    return std::nextafter(static_cast<real_t>(kFactors[k - kN] * scale), real_t(1e30));
  return static_cast<real_t>(in.ConsumeFloatingPointInRange<double>(-4 * scale, 4 * scale));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* e = std::getenv("AUV_FUZZ_SKIP_KNOWN");
  g_skip_known = e != nullptr && e[0] == '1';
  const sim::Scenario base =
      sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  for (int k = 0; k < 2; ++k) {
    sim::Scenario s = base;
    s.scheme = kSchemes[k];
    g_config[k] = sim::app_config(s, 1, can::FrameMode::kFd);
  }
  g_app = new VehicleApp;  // two controllers: too big for the stack
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const AppConfig& cfg = g_config[in.ConsumeIntegral<std::uint8_t>() & 1u];
  VehicleApp& app = *g_app;
  if (app.init(cfg) != Status::kOk) std::abort();
  const std::uint8_t me = cfg.controller.vehicle_index;
  const Vec5 tau_max = cfg.controller.limits.tau_max;
  const time_us h = cfg.controller.control_period;

  // The harness's own encoder and the decoder that reads the app's output persist too, reset
  // in place per input (the decoder is ~40 KB: no construction and zeroing per input).
  static can::Encoder enc;
  static can::Decoder out;
  enc.reset(cfg.frame_mode);
  out.reset();
  out.listen_none();
  out.listen(can::MessageKind::kForceCommand, 0xFFFF);
  can::CanFrame frames[can::kMaxFramesPerTransfer];
  time_us now = 1000000;  // receive clock = mission clock (lockstep)
  time_us t = now;
  bool have_fresh_nav = false;
  time_us fresh_nav_rx = 0;
  bool timeouts_changed = false;
  std::uint32_t sequence = 0;

  auto deliver = [&](std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) app.on_frame(frames[k], now);
  };
  for (int step = 0; step < kMaxSteps && in.remaining_bytes() > 0; ++step) {
    // Inputs of this period, then its step.
    for (int ev = 0; ev < 16 && in.remaining_bytes() > 0; ++ev) {
      const std::uint8_t kind = in.ConsumeIntegral<std::uint8_t>() % 8;
      if (kind == 7) break;
      now += in.ConsumeIntegralInRange<time_us>(0, 30000);
      if (kind <= 2) {  // navigation (the most common input)
        NavSolution nav;
        static const std::int64_t kAge[] = {0,       1,  20000,  20001,    100000,
                                            1000000, -1, -20000, -1000000, -4000000000000LL};
        std::int64_t age = kAge[in.ConsumeIntegral<std::uint8_t>() % 10];
        if (g_skip_known && age < 0) age = 0;
        nav.stamp = static_cast<time_us>(static_cast<std::int64_t>(now) - age);
        static const double kScale[5] = {50, 50, 10, 0.5, 3.2};
        static const double kRate[5] = {2, 1, 1, 0.2, 0.5};
        for (int k = 0; k < 5; ++k) {
          nav.eta[k] = edge(in, kScale[k]);
          nav.nu[k] = edge(in, kRate[k]);
        }
        const std::size_t n = enc.encode(me, nav, frames, can::kMaxFramesPerTransfer);
        deliver(n);
        if (n > 0 && age >= 0 && age <= 20000) {
          have_fresh_nav = true;
          fresh_nav_rx = now;
        }
      } else if (kind == 3) {
        LeaderReference ref;
        ref.helix.radius = edge(in, 35);
        ref.helix.angular_rate = edge(in, 0.0157);
        ref.helix.climb_rate = edge(in, 0.06);
        ref.helix.x_centre = edge(in, 100);
        ref.helix.y_centre = edge(in, 100);
        ref.helix.z0 = edge(in, 6);
        if (g_skip_known && (ref.helix.radius == 0 || ref.helix.angular_rate == 0)) continue;
        deliver(enc.encode(ref, frames, can::kMaxFramesPerTransfer));
      } else if (kind == 4) {
        ModeCommand m;
        m.mode = static_cast<VehicleMode>(in.ConsumeIntegralInRange<int>(0, 3));
        m.scheme = in.ConsumeIntegral<std::uint8_t>();
#if !AUV_FUZZ_APP_MPC
        // A switch to an MPC scheme becomes one to the other cheap scheme here (the MPC
        // target covers those switches); unknown and "no change" values stay.
        if (m.scheme == static_cast<std::uint8_t>(Scheme::kHierarchicalDlmpc)) {
          m.scheme = static_cast<std::uint8_t>(Scheme::kAstasmc);
        } else if (m.scheme == static_cast<std::uint8_t>(Scheme::kConventionalDlmpc)) {
          m.scheme = static_cast<std::uint8_t>(Scheme::kBackstepping);
        }
#endif
        deliver(enc.encode(me, m, frames, can::kMaxFramesPerTransfer));
      } else if (kind == 5) {
        ParameterCommand p;
        p.id = static_cast<ParameterId>(in.ConsumeIntegralInRange<int>(1, 3));
        p.value = static_cast<double>(edge(in, 0.5));
        const std::size_t n = enc.encode(me, p, frames, can::kMaxFramesPerTransfer);
        deliver(n);
        if (n > 0) timeouts_changed = true;
      } else {  // a neighbour's plan
        TrajectoryBroadcast b;
        b.vehicle_index = in.ConsumeIntegralInRange<std::uint8_t>(0, 3);
        b.length = in.ConsumeIntegralInRange<std::uint8_t>(0, kMaxHorizon + 1);
        std::int64_t age = in.ConsumeIntegralInRange<std::int64_t>(-200000, 2000000);
        if (g_skip_known && age < 0) age = 0;
        b.stamp = static_cast<time_us>(static_cast<std::int64_t>(now) - age);
        b.period = in.ConsumeBool() ? h : in.ConsumeIntegralInRange<time_us>(0, 10 * h);
        for (std::size_t k = 0; k < b.length; ++k) {
          for (int c = 0; c < 5; ++c) b.eta[k][c] = edge(in, c < 3 ? 50.0 : 3.0);
        }
        deliver(enc.encode(b, frames, can::kMaxFramesPerTransfer));
      }
    }
    // The step: the simulator's TimeSync at the next control instant.
    t = now > t + h ? now : t + h;
    now = t;
    TimeSync ts;
    ts.time = t;
    ts.sequence = ++sequence;
    ts.flags = kTimeSyncStep;
    deliver(enc.encode(ts, frames, can::kMaxFramesPerTransfer));
    time_us step_t = 0;
    if (!app.take_step_request(&step_t)) continue;  // (a refused sync: no step)
    app.step(step_t);
    bool force_sent = false;
    for (std::size_t k = 0; k < app.outbox_size(); ++k) {
      can::Decoded m;
      if (!out.accept(app.outbox()[k], now, &m) || m.type != can::DecodedType::kForce) continue;
      force_sent = true;
      for (int c = 0; c < 5; ++c) {
        const real_t v = m.force.tau[c];
        if (!std::isfinite(v) || std::fabs(v) > tau_max[c]) finding("force outside its box", step);
      }
    }
    const Vec5 tau = app.last_output().command.tau;
    for (int c = 0; c < 5; ++c) {
      if (!std::isfinite(tau[c]) || std::fabs(tau[c]) > tau_max[c]) {
        finding("the step's command is not finite or outside the box", step);
      }
    }
    const bool fresh = have_fresh_nav && !timeouts_changed && step_t >= fresh_nav_rx &&
                       step_t - fresh_nav_rx <= cfg.nav_timeout;
    if (fresh && !force_sent) finding("no force command while the inputs are fresh", step);
    app.clear_outbox();
  }
  return 0;
}
