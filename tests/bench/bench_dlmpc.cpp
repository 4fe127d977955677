// Timing of the hierarchical DLMPC: per layer and per full control step, over the
// paper scenario's recorded problem instances, at the default iteration cap and to convergence.
// Command: docs/solver.md; figures: docs/log/. Each benchmark times every instance
// individually (steady_clock around one solve) and reports median / p99 / max as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "firmware/control/formation_controller.hpp"
#include "firmware/control/mpc/gn_sqp.hpp"
#include "tests/support/dlmpc_instances.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;
using Clock = std::chrono::steady_clock;

namespace {

const std::vector<DlmpcInstance>& instances() {
  // Every control step of the first 30 s (start-up transient), every 10th after, 4 vehicles.
  static const std::vector<DlmpcInstance> v =
      test::record_instances("paper_dlmpc.toml", 120.0, 1, 30.0, 10);
  return v;
}

void stats(benchmark::State& state, std::vector<double> us, std::vector<double> it) {
  std::sort(us.begin(), us.end());
  std::sort(it.begin(), it.end());
  auto q = [](const std::vector<double>& v, double p) {
    return v.empty() ? 0.0 : v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
  };
  state.counters["n"] = static_cast<double>(us.size());
  state.counters["median_us"] = q(us, 0.5);
  state.counters["p99_us"] = q(us, 0.99);
  state.counters["max_us"] = q(us, 1.0);
  state.counters["it_median"] = q(it, 0.5);
  state.counters["it_p99"] = q(it, 0.99);
  state.counters["it_max"] = q(it, 1.0);
}

SolverSettings converge(SolverSettings s) {
  s.max_sqp_iterations = 400;
  s.max_qp_iterations = 20000;
  return s;
}

template <class Problem>
SolverStats solve_from(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s0,
                       const OcpSolution<Dims>& warm, bool to_convergence, OcpWorkspace<Dims>* w) {
  OcpSolution<Dims> sol = warm;
  const SolverStats st =
      GaussNewtonSqp<Problem>::solve(p, d, to_convergence ? converge(s0) : s0, w, &sol);
  benchmark::DoNotOptimize(sol);
  return st;
}

// One layer of a recorded instance from its warm start: 0 position, 1 velocity.
SolverStats solve_layer(const DlmpcInstance& in, int layer, bool to_convergence,
                        OcpWorkspace<Dims>* w) {
  if (layer == 0) {
    return solve_from(in.position_problem, in.position_data, in.position_settings, in.position_warm,
                      to_convergence, w);
  }
  return solve_from(in.velocity_problem, in.velocity_data, in.velocity_settings, in.velocity_warm,
                    to_convergence, w);
}

// layer: 0 position, 1 velocity; cap: 0 default, 1 to convergence.
void BM_Layer(benchmark::State& state) {
  const int layer = static_cast<int>(state.range(0));
  const bool full = state.range(1) != 0;
  std::vector<double> us, it;
  OcpWorkspace<Dims> w;
  for (auto _ : state) {
    us.clear();
    it.clear();
    for (const DlmpcInstance& in : instances()) {
      const auto t0 = Clock::now();
      const SolverStats st = solve_layer(in, layer, full, &w);
      const auto t1 = Clock::now();
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      it.push_back(st.qp_iterations);
    }
  }
  stats(state, us, it);
}
BENCHMARK(BM_Layer)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"velocity_layer", "to_convergence"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Both layers of one recorded step (position solve, then velocity solve, as in one control
// step), each instance timed kRepeats times and the minimum kept: on a shared machine a single
// timing can be preempted by milliseconds, the minimum over repeats of the same input cannot,
// so the maximum over instances of these minima is the measured worst case of the solver itself
// (docs/solver.md). Default cap only.
void BM_BothLayersMinOfRepeats(benchmark::State& state) {
  constexpr int kRepeats = 7;
  std::vector<double> us, it;
  OcpWorkspace<Dims> w;
  for (auto _ : state) {
    us.clear();
    it.clear();
    for (const DlmpcInstance& in : instances()) {
      double best = 1e300;
      SolverStats sp, sv;
      for (int r = 0; r < kRepeats; ++r) {
        const auto t0 = Clock::now();
        sp = solve_layer(in, 0, false, &w);
        sv = solve_layer(in, 1, false, &w);
        const auto t1 = Clock::now();
        best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
      us.push_back(best);
      it.push_back(sp.qp_iterations + sv.qp_iterations);
    }
  }
  stats(state, us, it);
}
BENCHMARK(BM_BothLayersMinOfRepeats)->Iterations(1)->Unit(benchmark::kMillisecond);

sim::Scenario paper_full_step_scenario(bool to_convergence) {
  sim::Scenario s = sim::load_scenario(test::scenario_path("paper_dlmpc.toml"));
  s.duration = 120.0;
  if (to_convergence) {
    s.controller.mpc.step_qp_iterations = 0;  // no joint budget either
    for (SolverSettings* m : {&s.controller.mpc.position, &s.controller.mpc.velocity}) {
      m->max_sqp_iterations = 400;
      m->max_qp_iterations = 20000;
    }
  }
  return s;
}

void memory_counters(benchmark::State& state) {
  state.counters["controller_bytes"] = static_cast<double>(sizeof(FormationController));
  state.counters["dlmpc_bytes"] = static_cast<double>(sizeof(FormationController::Dlmpc));
  state.counters["workspace_bytes"] = static_cast<double>(sizeof(OcpWorkspace<Dims>));
}

// The whole FormationController::step (reference, observer, both layers, data, diagnostics,
// broadcast) inside a SIL run of the paper scenario, scheme (a): every vehicle, every step,
// each step timed once as it happens.
void BM_FullStep(benchmark::State& state) {
  const bool full = state.range(0) != 0;
  std::vector<double> us, it;
  for (auto _ : state) {
    us.clear();
    it.clear();
    const sim::Scenario s = paper_full_step_scenario(full);
    Clock::time_point t0;
    sim::RunOptions opt;
    opt.on_controller_step_begin = [&](std::size_t, const FormationController&, time_us) {
      t0 = Clock::now();
    };
    opt.on_controller_step = [&](std::size_t, const FormationController&) {
      const auto t1 = Clock::now();
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    };
    opt.on_step = [&](const sim::RunLog& log) {
      for (const auto& v : log.steps.back()) it.push_back(v.diag.iterations);
    };
    sim::run_sil(s, opt);
  }
  stats(state, us, it);
  memory_counters(state);
}
BENCHMARK(BM_FullStep)
    ->Arg(0)
    ->Arg(1)
    ->ArgNames({"to_convergence"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// The same full steps at the default cap, each replayed kRepeats times on a copy of the
// controller taken right before the step (same state, same inputs, so the same computation)
// and the minimum kept: free of the multi-millisecond preemptions a shared machine inflicts
// on single timings (docs/solver.md). The SIL itself continues with the real controller.
void BM_FullStepMinOfRepeats(benchmark::State& state) {
  constexpr int kRepeats = 7;
  constexpr double kGoalUs = 300.0;  // host goal for the maximum (us)
  std::vector<double> us, it;
  double first_max = 0;
  int first_over = 0, best_over = 0;
  const auto copy = std::make_unique<FormationController>();
  for (auto _ : state) {
    us.clear();
    it.clear();
    first_max = 0;
    first_over = best_over = 0;
    const sim::Scenario s = paper_full_step_scenario(false);
    sim::RunOptions opt;
    opt.on_controller_step_begin = [&](std::size_t, const FormationController& c, time_us t) {
      double best = 1e300, first = 0;
      ControlOutput out;
      for (int r = 0; r < kRepeats; ++r) {
        *copy = c;
        const auto t0 = Clock::now();
        copy->step(t, &out);
        const auto t1 = Clock::now();
        benchmark::DoNotOptimize(out);
        const double dt = std::chrono::duration<double, std::micro>(t1 - t0).count();
        if (r == 0) first = dt;
        best = std::min(best, dt);
      }
      us.push_back(best);
      it.push_back(out.diag.iterations);
      first_max = std::max(first_max, first);
      if (first > kGoalUs) ++first_over;
      if (best > kGoalUs) ++best_over;
    };
    sim::run_sil(s, opt);
  }
  stats(state, us, it);
  memory_counters(state);
  // The first replay of each step is a single timing like BM_FullStep's: how many steps exceed
  // the goal once, and how many still do in their best replay (the code's own cost).
  state.counters["first_max_us"] = first_max;
  state.counters["first_over_300us"] = first_over;
  state.counters["min_over_300us"] = best_over;
}
BENCHMARK(BM_FullStepMinOfRepeats)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
