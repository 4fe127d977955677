// The in-box limit (sim_host/tools/min_time): on the paper scenario's AUV 3, with a coarse grid,
// the IPOPT answer must be a trajectory of the true plant inside the boxes that ends in the band,
// and no faster than physics allows nor slower than a controller that is known to get there.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/core/math.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/tools/min_time/min_time.hpp"

using namespace auv;
using namespace auv::sim;

namespace {

// Last control instant at which vehicle i is outside the band (docs/metrics.md), as the
// convergence time of that one vehicle.
double vehicle_convergence_time(const RunLog& log, std::size_t i) {
  double last = 0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const VehicleSample& v = log.steps[k][i];
    if (v.position_error > 0.2 || std::fabs(v.eta_error[3]) > 0.05 ||
        std::fabs(v.eta_error[4]) > 0.05) {
      last = log.t[k];
    }
  }
  return last;
}

}  // namespace

TEST_CASE("min_time: AUV 3 of the paper scenario, IPOPT answer checked on the true plant") {
  Scenario s = load_scenario(std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml");
  const std::size_t i = 2;
  MinTimeOptions o;
  o.intervals = 30;
  o.substeps = 4;
  o.hold = 3.0;
  o.hold_intervals = 10;
  const MinTimeResult r = solve_min_time(s, i, o);
  REQUIRE(r.solved);
  const MinTimeCheck c = min_time_check(s, i, r, o);
  // The shooting constraints hold to IPOPT's tolerance; what remains is tanh(nu / 1e-3) in place
  // of sign(nu) in the bias term (<= 0.3 N on a vehicle of several hundred kg: ~1e-4 m/s after
  // a few seconds).
  CHECK(c.state_defect < 1e-3);
  CHECK(c.force_excess < 1e-6);
  CHECK(c.band_excess < 1e-4);
  // Boxes imposed at the nodes only: between them the plant may overshoot by one interval's
  // velocity change at most (tau_max h / m ~ 500 N x 0.3 s / 200 kg).
  CHECK(c.velocity_excess < 0.05);
  CHECK(c.state_excess < 1e-3);

  // Not faster than going straight at the largest speed the linear velocity box allows.
  const ControllerConfig cfg = controller_config(s, i);
  const ReferenceSample ref = reference_at(cfg.reference, static_cast<real_t>(r.time));
  const Vec5d slot = ref.eta.cast<double>() + cfg.offset.cast<double>();
  const double dist = (slot.head<3>() - s.vehicles[i].eta0.head<3>()).norm();
  CHECK(r.time >= (dist - o.band_position) / s.nu_max.head<3>().norm());

  // Not slower than the backstepping law, which reaches the band inside the same force box.
  s.scheme = "backstepping";
  s.duration = 60.0;
  const RunLog log = run_sil(s);
  const double t_bs = vehicle_convergence_time(log, i);
  INFO("t_min = " << r.time << " s, backstepping " << t_bs << " s");
  CHECK(r.time <= t_bs);
}
