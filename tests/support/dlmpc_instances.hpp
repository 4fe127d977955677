// Recorded hierarchical-DLMPC problem instances along a SIL run (tests, IPOPT cross-check,
// benchmarks): each holds both layers' problem data and the warm start the controller used.
#pragma once

#include <string>
#include <vector>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::test {

using Dlmpc = FormationController::Dlmpc;
using Dims = Dlmpc::Dims;

struct DlmpcInstance {
  std::size_t vehicle = 0;
  double t = 0;
  SolverSettings position_settings, velocity_settings;
  Dlmpc::PositionProblem position_problem;
  OcpData<Dims> position_data;
  OcpSolution<Dims> position_warm;
  Dlmpc::VelocityProblem velocity_problem;
  OcpData<Dims> velocity_data;
  OcpSolution<Dims> velocity_warm;
};

inline std::string scenario_path(const std::string& name) {
  return std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/" + name;
}

// Runs `scenario` for `duration` s and records every `dense_every`-th control step while
// t < dense_until (the start-up transient) and every `sparse_every`-th after that.
inline std::vector<DlmpcInstance> record_instances(const std::string& scenario, double duration,
                                                   int dense_every, double dense_until,
                                                   int sparse_every) {
  sim::Scenario s = sim::load_scenario(scenario_path(scenario));
  s.duration = duration;
  s.scheme = "hierarchical_dlmpc";
  std::vector<DlmpcInstance> out;
  long step = -1;
  sim::RunOptions opt;
  opt.on_controller_step = [&](std::size_t i, const FormationController& c) {
    if (i == 0) ++step;
    const double t = static_cast<double>(step) * s.control_period;
    const int every = t < dense_until ? dense_every : sparse_every;
    if (step % every != 0) return;
    DlmpcInstance in;
    in.vehicle = i;
    in.t = t;
    in.position_settings = c.config().mpc.position;
    in.velocity_settings = c.config().mpc.velocity;
    in.position_problem = c.dlmpc()->position_problem();
    in.position_data = c.dlmpc()->position_data();
    in.position_warm = c.dlmpc()->position_warm_start();
    in.velocity_problem = c.dlmpc()->velocity_problem();
    in.velocity_data = c.dlmpc()->velocity_data();
    in.velocity_warm = c.dlmpc()->velocity_warm_start();
    out.push_back(in);
  };
  sim::run_sil(s, opt);
  return out;
}

}  // namespace auv::test
