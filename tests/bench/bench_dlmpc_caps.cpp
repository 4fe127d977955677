// The worst-case path of the hierarchical DLMPC, as the Cortex-M7 caps image runs it: both
// layers of recorded start-up instances of the paper scenario solved cold (no warm start) with
// the smallest positive tolerances, so every solve runs to its iteration caps. Meant for
// instruction counts, not timings (docs/log/2026-12-17-m7-step.md):
//   valgrind --tool=callgrind --toggle-collect='*GaussNewtonSqp*solve*'
//            build/host/tests/bench/bench_dlmpc_caps
#include <benchmark/benchmark.h>

#include <limits>
#include <vector>

#include "firmware/control/mpc/gn_sqp.hpp"
#include "tests/support/dlmpc_instances.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;

namespace {

const std::vector<DlmpcInstance>& instances() {
  // The first 2 s (start-up, every step) of one run, 4 vehicles: 80 instances.
  static const std::vector<DlmpcInstance> v =
      test::record_instances("paper_dlmpc.toml", 2.0, 1, 2.0, 1);
  return v;
}

SolverSettings at_caps(SolverSettings s) {
  s.step_tol = std::numeric_limits<real_t>::min();
  s.kkt_tol = std::numeric_limits<real_t>::min();
  s.state_tol = std::numeric_limits<real_t>::min();
  return s;
}

template <class Problem>
SolverStats solve_cold(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
                       OcpWorkspace<Dims>* w) {
  OcpSolution<Dims> sol;
  sol.valid = false;
  const SolverStats st = GaussNewtonSqp<Problem>::solve(p, d, at_caps(s), w, &sol);
  benchmark::DoNotOptimize(sol);
  return st;
}

void BM_BothLayersAtCaps(benchmark::State& state) {
  const std::vector<DlmpcInstance>& v = instances();
  OcpWorkspace<Dims> w;
  double qp = 0, qp_max = 0;
  for (auto _ : state) {
    qp = qp_max = 0;
    for (const DlmpcInstance& in : v) {
      const SolverStats sp =
          solve_cold(in.position_problem, in.position_data, in.position_settings, &w);
      const SolverStats sv =
          solve_cold(in.velocity_problem, in.velocity_data, in.velocity_settings, &w);
      const double n = sp.qp_iterations + sv.qp_iterations;
      qp += n;
      if (n > qp_max) qp_max = n;
    }
  }
  state.counters["instances"] = static_cast<double>(v.size());
  state.counters["qp_mean"] = v.empty() ? 0.0 : qp / static_cast<double>(v.size());
  state.counters["qp_max"] = qp_max;
}
BENCHMARK(BM_BothLayersAtCaps)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
