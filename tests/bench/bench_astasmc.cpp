// Cost of one scheme (c) control step on the host: FormationController::step with ASTASMC
// (consensus error, adaptive super-twisting, model inversion, broadcast rollout), and of the
// law alone. Run: build/tests/bench/bench_astasmc --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include "firmware/control/astasmc.hpp"
#include "firmware/control/formation_controller.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/reference/helix.hpp"

using namespace auv;

static void BM_FormationControllerStepAstasmc(benchmark::State& state) {
  ControllerConfig c;
  paper_controller_config(1, &c);
  c.scheme = Scheme::kAstasmc;
  FormationController fc;
  fc.configure(c);
  NavSolution nav;
  nav.eta = paper_initial_pose(1);
  fc.on_nav(nav);
  TrajectoryBroadcast b;
  b.vehicle_index = c.neighbours.index[0];
  b.period = c.control_period;
  b.length = static_cast<std::uint8_t>(c.horizon + 1);
  for (std::uint8_t k = 0; k < b.length; ++k) b.eta[k] = paper_initial_pose(0);
  fc.on_trajectory(b);
  ControlOutput out;
  time_us t = c.control_period;
  for (auto _ : state) {
    fc.step(t, &out);
    benchmark::DoNotOptimize(out.command.tau.data());
    t += c.control_period;
  }
}
BENCHMARK(BM_FormationControllerStepAstasmc);

static void BM_AstasmcLawStep(benchmark::State& state) {
  const Model m = nominal_model(vehicle_params_set_a());
  AstasmcLaw law;
  law.configure(astasmc_gains_default(), m, Vec5::Constant(R(500)), R(0.1));
  const ReferenceSample ref = helix_reference(helix_params_paper(), R(10));
  NeighbourSet none;
  AstasmcInput in;
  in.eta = paper_initial_pose(0);
  in.nu = Vec5::Constant(R(0.3));
  in.eta_ir = ref.eta;
  in.eta_r_dot = ref.eta_dot;
  in.eta_r_ddot = ref.eta_ddot;
  in.neighbours = &none;
  in.neighbour = nullptr;
  in.neighbour_valid = nullptr;
  AstasmcOutput out;
  for (auto _ : state) {
    law.step(in, &out);
    benchmark::DoNotOptimize(out.tau.data());
  }
}
BENCHMARK(BM_AstasmcLawStep);
