// Scheme (a) with the firmware's defaults: neighbour targets past the end of a broadcast, the
// paper scenario's convergence, steady error, limits and Lyapunov constraints without a
// [hierarchical_dlmpc] table, and a steady along-track offset that does not grow with the
// disturbance.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "firmware/control/controller_config.hpp"
#include "firmware/control/mpc/neighbour_targets.hpp"
#include "firmware/model/vehicle_params.hpp"
#include "firmware/reference/helix.hpp"
#include "sim_host/compare/in_box_limit.hpp"
#include "sim_host/compare/metric_table.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

using namespace auv;

namespace {

constexpr bool kDouble = sizeof(real_t) == 8;
constexpr int kN = static_cast<int>(kDefaultHorizon);

std::string scenario(const char* name) {
  return std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/" + name;
}

// Broadcast of eta(stamp + k h), k = 0..N, as a neighbour sends it.
template <class F>
TrajectoryBroadcast broadcast(F eta, time_us stamp, time_us period) {
  TrajectoryBroadcast b;
  b.length = static_cast<std::uint8_t>(kN + 1);
  b.stamp = stamp;
  b.period = period;
  for (int k = 0; k <= kN; ++k) b.eta[static_cast<std::size_t>(k)] = eta(stamp + period * k);
  return b;
}

// Per vehicle, own convergence time / own in-box limit (sim_host/scenarios/limits/).
std::vector<double> limit_ratios(const sim::Scenario& s, const sim::Summary& sum,
                                 const char* file) {
  const std::vector<double> limit =
      sim::vehicle_limits(s, sim::read_limit_file(sim::limit_file_for(scenario(file))));
  std::vector<double> r;
  for (std::size_t i = 0; i < limit.size() && i < sum.vehicle_convergence_time.size(); ++i) {
    r.push_back(sum.vehicle_convergence_time[i] / limit[i]);
  }
  return r;
}

// Mean along-track error of vehicle i over t >= from: (p - p_ir) projected on the reference's
// horizontal heading psi_r. A lag behind the slot is negative.
double mean_along_track(const sim::RunLog& log, std::size_t i, double from) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    if (log.t[k] < from) continue;
    const sim::VehicleSample& v = log.steps[k][i];
    const double psi = v.eta_ref[4];
    sum += v.eta_error[0] * std::cos(psi) + v.eta_error[1] * std::sin(psi);
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

}  // namespace

TEST_CASE("neighbour targets past a broadcast's end follow the neighbour's motion") {
  NeighbourSet set;
  set.count = 1;
  set.index[0] = 0;
  set.weight[0] = R(1);
  set.relative[0] << R(0), R(6), R(0), R(0), R(0);
  const time_us h = 100000;
  std::array<TrajectoryBroadcast, kMaxNeighbours> plans{};
  std::array<bool, kMaxNeighbours> have{};
  have[0] = true;
  std::array<real_t, kMaxNeighbours> w{};
  std::array<std::array<Vec5, kN + 1>, kMaxNeighbours> target{};

  SECTION("constant acceleration: exact") {
    const auto eta = [](time_us t) {
      const real_t s = static_cast<real_t>(t) * R(1e-6);
      Vec5 e;
      e << R(1) + R(0.5) * s + R(0.02) * s * s, R(-2) - R(0.3) * s, R(0.01) * s * s, R(0),
          R(1) + R(0.05) * s;
      return e;
    };
    plans[0] = broadcast(eta, 5 * h, h);
    // One step old, as broadcasts arrive: the last target is one sample past the end.
    REQUIRE(neighbour_targets<kN>(set, 6 * h, &plans, &have, &w, &target) == 1);
    for (int k = 0; k <= kN; ++k) {
      const Vec5 want = eta(6 * h + h * k) + set.relative[0];
      const Vec5 got = target[0][static_cast<std::size_t>(k)];
      CHECK((got - want).cwiseAbs().maxCoeff() <= (kDouble ? R(1e-12) : R(2e-5)));
    }
  }

  SECTION("the paper's helix: within the third-difference bound, not |eta_r'| h behind") {
    const HelixParams hp = helix_params_paper();
    const auto eta = [&](time_us t) { return helix_reference(hp, seconds(t)).eta; };
    plans[0] = broadcast(eta, 1000 * h, h);
    REQUIRE(neighbour_targets<kN>(set, 1001 * h, &plans, &have, &w, &target) == 1);
    const Vec5 want = eta(1001 * h + h * kN) + set.relative[0];
    const Vec5 got = target[0][static_cast<std::size_t>(kN)];
    // Newton's quadratic extrapolation one sample on: error |eta'''| h^3 = R w^3 h^3 = 1.4e-7 m
    // (holding the last pose instead: |eta'| h = 5.5 cm).
    const real_t w_rate = hp.angular_rate;
    const real_t bound = hp.radius * w_rate * w_rate * w_rate * R(1e-3);
    const real_t err = (got - want).head<3>().norm();
    CHECK(err <= (kDouble ? R(1.01) * bound : R(2e-5)));
    const Vec5 held = plans[0].eta[kN] + set.relative[0];
    CHECK((held - want).head<3>().norm() > R(0.05));
  }

  SECTION("a stale broadcast is extrapolated no further than one horizon") {
    const auto eta = [](time_us t) {
      Vec5 e;
      e << static_cast<real_t>(t) * R(1e-6), R(0), R(0), R(0), R(0);
      return e;
    };
    plans[0] = broadcast(eta, 0, h);
    REQUIRE(neighbour_targets<kN>(set, 100 * h, &plans, &have, &w, &target) == 1);
    // x = 1 m/s: the held extrapolation is at t = (2 N) h, the broadcast's end plus N samples.
    CHECK(std::fabs(target[0][0][0] - R(2 * kN) * R(0.1)) <= R(1e-5));
    CHECK(target[0][kN][0] == target[0][0][0]);
  }
}

TEST_CASE(
    "scheme (a), firmware defaults: paper scenario converges fast, offset-free, in the boxes") {
  sim::Scenario s = sim::load_scenario(scenario("paper.toml"));
  s.scheme = "hierarchical_dlmpc";
  s.duration = 200.0;
  const sim::RunLog log = sim::run_sil(s);
  const sim::Summary sum = sim::summarize(log);
  INFO(sim::format_summary(sum, "hierarchical_dlmpc, defaults"));
  CHECK(sum.convergence_time > 0);
  CHECK(sum.convergence_time <= 13.0);
  // Mean |p_3 - p_3r| over t >= 130 s: the held-end neighbour targets left 1.9 mm here.
  CHECK(sum.tracked_mean_error <= (kDouble ? 10e-6 : 30e-6));
  CHECK(sum.force_violations == 0);
  CHECK(sum.velocity_violations == 0);
  CHECK(sum.state_violations == 0);
  CHECK(sum.controller_faults == 0);
  const double tol = kDouble ? 1e-9 : 1e-4;
  long lyapunov_misses = 0, fallbacks = 0;
  for (const auto& row : log.steps) {
    for (const sim::VehicleSample& v : row) {
      fallbacks += v.diag.mpc_fallback ? 1 : 0;
      const double bp = static_cast<double>(v.diag.v_p_rate_bound);
      const double bv = static_cast<double>(v.diag.v_v_rate_bound);
      if (static_cast<double>(v.diag.v_p_rate_cmd) > bp + tol * (1.0 + std::fabs(bp))) {
        ++lyapunov_misses;
      }
      if (static_cast<double>(v.diag.v_v_rate_cmd) > bv + tol * (1.0 + std::fabs(bv))) {
        ++lyapunov_misses;
      }
    }
  }
  CHECK(fallbacks == 0);
  CHECK(lyapunov_misses == 0);
  // The summary counts the same (step, vehicle) pairs: every one checked, none missed.
  CHECK(sum.lyapunov_checked == static_cast<long>(log.steps.size() * log.steps[0].size()));
  CHECK(sum.lyapunov_violations == 0);
  // Between the 10 Hz samples too: no plant step outside the force, velocity or state box.
  CHECK(log.plant_rate.step == s.plant_step);
  CHECK(sum.force_time_outside == 0);
  CHECK(sum.velocity_time_outside == 0);
  CHECK(sum.state_time_outside == 0);
  // Against physics: the median over vehicles of own convergence time / own in-box limit.
  const std::vector<double> ratio = limit_ratios(s, sum, "paper.toml");
  REQUIRE(ratio.size() == 4);
  for (double r : ratio) CHECK(r >= 1.0);  // a limit no controller can beat
  CHECK(sim::median_ratio(ratio) <= 1.2);
}

TEST_CASE("scheme (a): the gated formation coupling lets the vehicles near their slots go") {
  // Paper scenario: AUV 4 starts 4.8 s from its slot (in-box limit) and listens to AUV 3, which
  // needs 8 s. With the full coupling (Qij = Q1 on the positions) AUV 4 waits for AUV 3; gated
  // by AUV 3's slot error against its own it goes ahead, and the fleet is no slower.
  auto run = [](real_t radius) {
    sim::Scenario s = sim::load_scenario(scenario("paper.toml"));
    s.scheme = "hierarchical_dlmpc";
    s.duration = 60.0;
    s.controller.mpc.coupling_radius = radius;
    const sim::Summary sum = sim::summarize(sim::run_sil(s));
    return std::make_pair(sum, limit_ratios(s, sum, "paper.toml"));
  };
  REQUIRE(MpcSettings{}.coupling_radius > R(0));
  const auto [gated, gated_ratio] = run(MpcSettings{}.coupling_radius);
  const auto [full, full_ratio] = run(R(0));
  INFO(sim::format_summary(gated, "gated coupling") << sim::format_summary(full, "full coupling"));
  REQUIRE(gated_ratio.size() == 4);
  REQUIRE(full_ratio.size() == 4);
  CHECK(full_ratio[3] > 2.0);
  // AUV 3 needs 1.4x (depth on the heave box, the pitch held to the reference), so the median
  // of four reaches 1.2 only with AUV 4 at most 2 x 1.2 - 1.10 = 1.30x.
  CHECK(gated_ratio[3] <= 1.3);
  CHECK(gated.convergence_time <= full.convergence_time);
  CHECK(gated.velocity_time_outside == 0);
  CHECK(gated.lyapunov_violations == 0);
}

TEST_CASE("scheme (a): the steady along-track offset does not grow with the disturbance") {
  double along[2];
  const char* files[2] = {"paper.toml", "paper_5x_disturbance.toml"};
  for (int i = 0; i < 2; ++i) {
    sim::Scenario s = sim::load_scenario(scenario(files[i]));
    s.scheme = "hierarchical_dlmpc";
    s.duration = 160.0;
    const sim::RunLog log = sim::run_sil(s);
    along[i] = mean_along_track(log, 2, 130.0);
  }
  INFO("mean along-track error of AUV 3, t >= 130 s: 1x " << along[0] << " m, 5x " << along[1]
                                                          << " m");
  // Held-end targets: -1.9 mm at 1x and growing with the disturbance. Extrapolated: what is
  // left is the cross-track and vertical response to the oscillating disturbance, whose mean
  // along the track is below a micrometre in both.
  const double bound = kDouble ? 2e-6 : 10e-6;
  CHECK(std::fabs(along[0]) <= bound);
  CHECK(std::fabs(along[1]) <= bound);
}

TEST_CASE(
    "scheme (a), firmware defaults: the braking box beats (b) on the harder sea, in the boxes") {
  // Seed 1, 60 s (every scheme converges within 20 s). The braking box (on seed 1 the yaw
  // budget alone gets the same 17.1 s, so the slower comparison run has neither) brings (a) below
  // (b) here (docs/solver.md, "Velocity box"); the claim of docs/results.md is that (a) is the
  // faster one while leaving the velocity box for at most 2 % of (b)'s time and the state box
  // never.
  auto run = [](const char* scheme, real_t brake_share) {
    sim::Scenario s = sim::load_scenario(scenario("harder_sea.toml"));
    s.scheme = scheme;
    s.duration = 60.0;
    s.controller.mpc.brake_share = brake_share;
    if (brake_share == R(0)) s.controller.mpc.yaw_budget_share = R(0);
    return sim::summarize(sim::run_sil(s));
  };
  REQUIRE(MpcSettings{}.brake_share > R(0));
  const sim::Summary a = run("hierarchical_dlmpc", MpcSettings{}.brake_share);
  const sim::Summary a_off = run("hierarchical_dlmpc", R(0));
  const sim::Summary b = run("conventional_dlmpc", MpcSettings{}.brake_share);
  INFO(sim::format_summary(a, "(a) defaults")
       << sim::format_summary(a_off, "(a) no braking box, no yaw budget")
       << sim::format_summary(b, "(b)"));
  REQUIRE(a.convergence_time > 0);
  REQUIRE(b.convergence_time > 0);
  CHECK(a.convergence_time <= b.convergence_time);
  CHECK(a.convergence_time < a_off.convergence_time);
  CHECK(a.state_time_outside == 0);
  CHECK(a.velocity_time_outside <= 0.02 * b.velocity_time_outside);
  CHECK(a.lyapunov_violations == 0);
  CHECK(a.controller_faults == 0);
}

TEST_CASE("scheme (a): the attitude rate budget brings the harder sea within 1.2x of the limit") {
  // Seeds 1-4, 40 s (every vehicle converges within 20 s), per-vehicle convergence / in-box
  // limit over the 16 (seed, vehicle) pairs. Without the budget the attitude weight keeps pitch
  // and yaw on the reference all the way (median 1.25: AUV 1 and 2 cannot yaw to use the sway
  // axis); with the yaw budget they may leave it while far from the slot and come back within
  // the rate limit (median 1.17,
  // docs/log/2026-12-17-harder-sea-attitude.md).
  auto median_over_seeds = [](real_t pitch, real_t yaw, double* velocity_out, double* state_out,
                              long* lyapunov) {
    std::vector<double> all;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      sim::Scenario s = sim::load_scenario(scenario("harder_sea.toml"));
      s.scheme = "hierarchical_dlmpc";
      s.duration = 40.0;
      s.seed = seed;
      s.controller.mpc.pitch_budget_share = pitch;
      s.controller.mpc.yaw_budget_share = yaw;
      const sim::Summary sum = sim::summarize(sim::run_sil(s));
      const std::vector<double> r = limit_ratios(s, sum, "harder_sea.toml");
      REQUIRE(r.size() == 4);
      all.insert(all.end(), r.begin(), r.end());
      *velocity_out = std::max(*velocity_out, sum.velocity_time_outside);
      *state_out = std::max(*state_out, sum.state_time_outside);
      *lyapunov += sum.lyapunov_violations;
    }
    return sim::median_ratio(all);
  };
  REQUIRE(MpcSettings{}.yaw_budget_share > R(0));
  double v_on = 0, s_on = 0, v_off = 0, s_off = 0;
  long l_on = 0, l_off = 0;
  const double on = median_over_seeds(MpcSettings{}.pitch_budget_share,
                                      MpcSettings{}.yaw_budget_share, &v_on, &s_on, &l_on);
  const double off = median_over_seeds(R(0), R(0), &v_off, &s_off, &l_off);
  INFO("median convergence / in-box limit: budget "
       << on << ", none " << off << "; velocity out (max over seeds) " << v_on << " s / " << v_off
       << " s");
  CHECK(off > 1.2);
  CHECK(on <= 1.2);
  CHECK(s_on == 0);
  CHECK(l_on == 0);
  // The velocity box: of the order of what the defaults without the budget leave (tenths of a
  // second over 40 s, against (b)'s ~80 s over 300 s).
  CHECK(v_on <= 0.5);
}

TEST_CASE("force-limited velocity box: damping root, Munk cap, undamped axes, off by default") {
  const VehicleParams p = vehicle_params_set_a();
  Limits l;
  l.nu_max << R(2), R(1.2), R(0.7), R(0.1), R(0.3);
  l.tau_max << R(250), R(250), R(250), R(60), R(60);
  l.z_min = R(-100);
  l.z_max = R(20);
  l.theta_max = R(0.5);
  CHECK(force_limited_velocity(p, l, MpcSettings{}.force_share, MpcSettings{}.munk_share) ==
        l.nu_max);
  // Full thrust against the nominal damping: 70 u + 100 u^2 = 250 and 100 v + 200 v^2 = 250.
  const Vec5 cap = force_limited_velocity(p, l, R(1), R(0));
  const real_t tol = kDouble ? R(1e-12) : R(1e-5);
  for (int k = 0; k < 2; ++k) {
    const real_t v = cap[k];
    CHECK(std::fabs(p.linear_damping[k] * v + p.quadratic_damping[k] * v * v - R(250)) <=
          R(250) * tol);
  }
  CHECK(cap[2] == l.nu_max[2]);  // 0.90 m/s held in heave: the box's 0.7 binds
  // The Munk yaw moment (m22 - m11) u v of the capped diagonal is held to half of N_max.
  const Vec5 munk = force_limited_velocity(p, l, R(1), R(0.5));
  CHECK(std::fabs((p.mass[1] - p.mass[0]) * munk[0] * munk[1] - R(30)) <= R(30) * tol);
  CHECK(munk[1] < cap[1]);
  // Zero damping (allowed by validation): nothing limits the speed but the box.
  VehicleParams free = p;
  free.linear_damping.setZero();
  free.quadratic_damping.setZero();
  const Vec5 open = force_limited_velocity(free, l, R(1), R(0));
  CHECK(open == l.nu_max);
  // Linear damping only: v = share tau / d_l.
  free.linear_damping[0] = R(500);
  CHECK(std::fabs(force_limited_velocity(free, l, R(1), R(0))[0] - R(0.5)) <= tol);
}

TEST_CASE("scheme (a), firmware defaults: every shipped scenario converges inside the boxes") {
  // Scenarios that carry a [hierarchical_dlmpc] table on purpose: paper_dlmpc.toml pins the
  // weights the solver's recorded instances and benchmarks were made with, and
  // paper_table2_weights.toml is the documented row of Table 2's weights, which do not converge
  // on vehicle set A (docs/solver.md, "Weights"). Every other scenario must run without one.
  const std::set<std::string> with_table = {"paper_dlmpc.toml", "paper_table2_weights.toml"};
  // The harder sea's 250 N / 60 N m cannot hold the whole velocity box against its damping and
  // Munk moments (docs/results.md): there the velocity box is left briefly, the state box never.
  const std::set<std::string> velocity_box_left = {"harder_sea.toml"};
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(scenario(""))) {
    if (e.path().extension() == ".toml") files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 7);
  for (const std::string& f : files) {
    std::ifstream in(scenario(f.c_str()));
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool has_table = text.find("\n[hierarchical_dlmpc]") != std::string::npos;
    INFO(f);
    CHECK(has_table == (with_table.count(f) == 1));
    if (has_table) continue;
    sim::Scenario s = sim::load_scenario(scenario(f.c_str()));
    s.scheme = "hierarchical_dlmpc";
    s.duration = 60.0;  // every one converges in under 30 s; the rest shows it holds
    const sim::RunLog log = sim::run_sil(s);
    const sim::Summary sum = sim::summarize(log);
    INFO(sim::format_summary(sum, f));
    CHECK(sum.convergence_time > 0);
    CHECK(sum.controller_faults == 0);
    CHECK(sum.lyapunov_violations == 0);
    CHECK(sum.force_time_outside == 0);
    CHECK(sum.state_time_outside == 0);
    if (velocity_box_left.count(f) == 0) CHECK(sum.velocity_time_outside == 0);
  }
}
