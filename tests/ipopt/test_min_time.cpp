// The in-box limit (sim_host/tools/min_time): on the paper scenario's AUV 3, with a coarse grid,
// the IPOPT answer must be a trajectory of the true plant inside the boxes that ends in the band,
// no faster than physics allows, and no slower than any measured controller that gets there
// without leaving the boxes (it is a lower bound). Both starting points are checked: the
// straight line and a warm start from a closed-loop run.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "firmware/core/math.hpp"
#include "firmware/reference/path.hpp"
#include "sim_host/compare/in_box_limit.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/tools/min_time/min_time.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

struct Measured {
  std::vector<double> best_in_box;  // s, per vehicle (infinity: no in-box scheme converged)
  std::vector<std::string> best_scheme;
  RunLog warm_log;  // scheme (a)'s run, for the warm start
  std::vector<double> warm_arrival;
};

// Every scheme on the paper scenario; per vehicle the best convergence time among the runs that
// never leave the force, velocity or state box at any plant step.
Measured measure(Scenario s) {
  Measured m;
  m.best_in_box.assign(s.vehicles.size(), std::numeric_limits<double>::infinity());
  m.best_scheme.assign(s.vehicles.size(), "none");
  s.duration = 60.0;
  for (const char* name : {"hierarchical_dlmpc", "conventional_dlmpc", "astasmc", "backstepping"}) {
    s.scheme = name;
    RunLog log = run_sil(s);
    const Summary sum = summarize(log);
    const bool in_box = sum.force_time_outside == 0 && sum.velocity_time_outside == 0 &&
                        sum.state_time_outside == 0;
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      const double t = sum.vehicle_convergence_time[i];
      if (in_box && t > 0 && t < m.best_in_box[i]) {
        m.best_in_box[i] = t;
        m.best_scheme[i] = name;
      }
    }
    if (s.scheme == "hierarchical_dlmpc") {
      m.warm_arrival = sum.vehicle_convergence_time;
      m.warm_log = std::move(log);
    }
  }
  return m;
}

void check_solution(const Scenario& s, std::size_t i, const MinTimeOptions& o,
                    const MinTimeResult& r, const Measured& m) {
  REQUIRE(r.solved);
  const MinTimeCheck c = min_time_check(s, i, r, o);
  const PlantSpec spec = plant_spec(s, i);
  // The shooting constraints hold to IPOPT's tolerance; what remains is tanh(nu / eps) in place
  // of sign(nu) in the bias term: at most |bias| / m of acceleration while |nu| < a few eps, i.e.
  // a velocity defect below max |bias| / m x (interval), and its integral on the position.
  const double h = r.time / o.intervals;
  double bias_dv = 0, box_dv = 0;
  for (int k = 0; k < 5; ++k) {
    bias_dv = std::max(bias_dv, std::fabs(spec.disturbance.bias[k]) / spec.model.mass[k] * h);
    box_dv = std::max(box_dv, s.tau_max[k] / spec.model.mass[k] * h);
  }
  INFO("defect " << c.state_defect << " (bound " << bias_dv << "), velocity excess "
                 << c.velocity_excess << " (bound " << box_dv << ")");
  CHECK(c.state_defect < std::max(bias_dv, 1e-6));
  CHECK(c.force_excess < 1e-6);
  CHECK(c.band_excess < 1e-4);
  // Boxes imposed at the nodes only: between two nodes inside the box the plant may overshoot by
  // less than one interval's velocity change at full force (tau_max h / m).
  CHECK(c.velocity_excess < box_dv);
  CHECK(c.state_excess < 1e-3);

  // Not faster than going straight at the largest speed the linear velocity box allows.
  const ControllerConfig cfg = controller_config(s, i);
  const ReferenceSample ref = reference_at(cfg.reference, static_cast<real_t>(r.time));
  const Vec5d slot = ref.eta.cast<double>() + cfg.offset.cast<double>();
  const double dist = (slot.head<3>() - s.vehicles[i].eta0.head<3>()).norm();
  CHECK(r.time >= (dist - o.band_position) / s.nu_max.head<3>().norm());

  // A lower bound: not slower than the best measured scheme that keeps every box.
  INFO("t_min = " << r.time << " s; best in-box scheme " << m.best_scheme[i] << " "
                  << m.best_in_box[i] << " s");
  REQUIRE(std::isfinite(m.best_in_box[i]));
  CHECK(r.time <= m.best_in_box[i]);
}

}  // namespace

TEST_CASE("min_time: AUV 3 of the paper scenario, IPOPT answer checked on the true plant") {
  const Scenario s = load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  const std::size_t i = 2;
  MinTimeOptions o;
  o.intervals = 30;
  o.substeps = 4;
  o.hold = 3.0;
  o.hold_intervals = 10;
  const Measured m = measure(s);

  SECTION("from a straight line") {
    const MinTimeResult r = solve_min_time(s, i, o);
    check_solution(s, i, o, r, m);
  }
  SECTION("warm-started from scheme (a)'s closed-loop run") {
    REQUIRE(m.warm_arrival[i] > 0);
    const WarmStart w = warm_start_from_run(m.warm_log, i, m.warm_arrival[i]);
    const MinTimeResult r = solve_min_time(s, i, o, &w);
    check_solution(s, i, o, r, m);
  }
}

TEST_CASE("min_time: the shipped paper limits are no slower than the best in-box scheme") {
  // The limit file the comparison table reads (sim_host/scenarios/limits/paper.csv), against the
  // measured schemes of this build, vehicle by vehicle.
  const std::string path = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";
  const Scenario s = load_scenario(path);
  const std::vector<double> limit = vehicle_limits(s, read_limit_file(limit_file_for(path)));
  const Measured m = measure(s);
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    INFO("AUV " << i + 1 << ": limit " << limit[i] << " s, best in-box " << m.best_scheme[i] << " "
                << m.best_in_box[i] << " s");
    REQUIRE(limit[i] > 0);
    CHECK(limit[i] <= m.best_in_box[i]);
  }
}
