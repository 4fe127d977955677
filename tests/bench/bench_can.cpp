// Timing of the CAN protocol and the vehicle program's periodic step.
//   build/tests/bench_can --benchmark_min_time=0.2
// Figures go to docs/protocol.md ("Cost"), with the command and the machine.
#include <benchmark/benchmark.h>

#include <string>

#include "firmware/app/vehicle_app.hpp"
#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

using namespace auv;

namespace {

TrajectoryBroadcast plan() {
  TrajectoryBroadcast b;
  b.vehicle_index = 1;
  b.length = static_cast<std::uint8_t>(kDefaultHorizon + 1);
  b.period = 100000;
  for (std::uint8_t k = 0; k < b.length; ++k) b.eta[k] << R(30), R(k), R(-6), R(0.01), R(1.5);
  return b;
}

void BM_EncodeTrajectory(benchmark::State& state) {
  can::Encoder enc(static_cast<can::FrameMode>(state.range(0)));
  static can::CanFrame frames[can::kMaxFramesPerTransfer];
  TrajectoryBroadcast b = plan();
  for (auto _ : state) {
    b.stamp += 100000;
    benchmark::DoNotOptimize(enc.encode(b, frames, can::kMaxFramesPerTransfer));
  }
}
BENCHMARK(BM_EncodeTrajectory)->Arg(0)->Arg(1)->ArgName("classic");

void BM_DecodeTrajectory(benchmark::State& state) {
  can::Encoder enc(static_cast<can::FrameMode>(state.range(0)));
  static can::CanFrame frames[can::kMaxFramesPerTransfer];
  can::Decoder dec;
  can::Decoded m;
  TrajectoryBroadcast b = plan();
  for (auto _ : state) {
    state.PauseTiming();
    b.stamp += 100000;
    const std::size_t n = enc.encode(b, frames, can::kMaxFramesPerTransfer);
    state.ResumeTiming();
    for (std::size_t k = 0; k < n; ++k)
      benchmark::DoNotOptimize(dec.accept(frames[k], b.stamp, &m));
  }
}
BENCHMARK(BM_DecodeTrajectory)->Arg(0)->Arg(1)->ArgName("classic");

void BM_NavRoundTrip(benchmark::State& state) {
  can::Encoder enc;
  can::Decoder dec;
  can::Decoded m;
  can::CanFrame frames[2];
  NavSolution nav;
  nav.eta << R(30), R(5), R(-6), R(0.01), R(1.5);
  nav.nu << R(0.5), R(0), R(0), R(0), R(0.01);
  for (auto _ : state) {
    nav.stamp += 20000;
    const std::size_t n = enc.encode(1, nav, frames, 2);
    for (std::size_t k = 0; k < n; ++k)
      benchmark::DoNotOptimize(dec.accept(frames[k], nav.stamp, &m));
  }
}
BENCHMARK(BM_NavRoundTrip);

// One control period of vehicle 2 of the paper scenario (backstepping): 5 navigation samples,
// a neighbour's trajectory, the TimeSync, the step and its outbox.
void BM_AppPeriod(benchmark::State& state) {
  const sim::Scenario s =
      sim::load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  static VehicleApp app;
  app.init(sim::app_config(s, 1, can::FrameMode::kFd));
  can::Encoder sim_enc, nb_enc;
  static can::CanFrame frames[can::kMaxFramesPerTransfer];
  NavSolution nav;
  nav.eta << R(30), R(5), R(-6), R(0.01), R(1.5);
  nav.nu << R(0.5), R(0), R(0), R(0), R(0.01);
  TrajectoryBroadcast nb = plan();
  nb.vehicle_index = 0;
  time_us t = 0;
  for (auto _ : state) {
    for (int k = 0; k < 5; ++k) {
      nav.stamp = t + static_cast<time_us>(k) * 20000;
      const std::size_t n = sim_enc.encode(1, nav, frames, 2);
      for (std::size_t f = 0; f < n; ++f) app.on_frame(frames[f], t);
    }
    nb.stamp = t;
    std::size_t n = nb_enc.encode(nb, frames, can::kMaxFramesPerTransfer);
    for (std::size_t f = 0; f < n; ++f) app.on_frame(frames[f], t);
    t += 100000;
    TimeSync ts;
    ts.time = t;
    ts.flags = kTimeSyncStep;
    n = sim_enc.encode(ts, frames, 1);
    app.on_frame(frames[0], t);
    time_us step_t = 0;
    app.take_step_request(&step_t);
    app.step(step_t);
    benchmark::DoNotOptimize(app.outbox_size());
    app.clear_outbox();
  }
}
BENCHMARK(BM_AppPeriod);

}  // namespace

BENCHMARK_MAIN();
