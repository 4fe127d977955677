// Cost of one observer update (one navigation sample) per kind, on a vehicle in a steady turn
// with a disturbance, so the implicit solve does its typical number of iterations.
//   build/tests/bench/bench_observer --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include "firmware/model/vehicle_params.hpp"
#include "firmware/observer/disturbance_observer.hpp"

namespace {

using namespace auv;

void BM_ObserverUpdate(benchmark::State& state) {
  const Model m = nominal_model(vehicle_params_set_a());
  ObserverSettings s;
  s.kind = static_cast<ObserverKind>(state.range(0));
  DisturbanceObserver obs;
  if (obs.configure(s, m) != ObserverCheck::kOk) state.SkipWithError("configure");
  NavSolution nav;
  nav.eta << R(10), R(-5), R(-20), R(0.05), R(1.0);
  nav.nu << R(0.6), R(0.02), R(0.01), R(0.0), R(0.05);
  Vec5 tau;
  tau << R(80), R(5), R(3), R(1), R(4);
  obs.update(nav, tau);
  // Samples of a vehicle moving along its velocity with a small unmodelled push, replayed.
  constexpr int kSamples = 256;
  NavSolution samples[kSamples];
  for (int k = 0; k < kSamples; ++k) {
    samples[k] = nav;
    const real_t t = R(0.02) * static_cast<real_t>(k + 1);
    samples[k].eta += t * (kinematics_J(nav.eta) * nav.nu) + R(0.01) * t * t * Vec5::Ones();
  }
  int k = 0;
  time_us stamp = nav.stamp;
  for (auto _ : state) {
    NavSolution n = samples[k];
    stamp += 20000;
    n.stamp = stamp;
    if (++k == kSamples) {
      k = 0;
      obs.reset(n);  // start the replay again from a fresh estimate
    } else {
      benchmark::DoNotOptimize(obs.update(n, tau));
    }
    benchmark::DoNotOptimize(obs.z3());
  }
  state.counters["max_iterations"] = obs.max_solver_iterations();
  state.SetLabel(observer_kind_name(s.kind));
}

}  // namespace

BENCHMARK(BM_ObserverUpdate)
    ->Arg(static_cast<int>(ObserverKind::kFftes))
    ->Arg(static_cast<int>(ObserverKind::kFtesHomogeneous))
    ->Arg(static_cast<int>(ObserverKind::kFtesThirdOrder))
    ->Arg(static_cast<int>(ObserverKind::kLeso));
