// auv_min_time: the in-box limit of a scenario (min_time.hpp), per vehicle.
//   auv_min_time -s sim_host/scenarios/paper.toml [--seed N | --seeds K [--first-seed N]]
//                [--vehicle I] [--intervals K] [--warm-start SCHEME|none] [-o FILE]
// Prints one line per (seed, vehicle): minimum time to enter (and hold) the convergence band,
// IPOPT's status and the re-simulation check; then the fleet's limit (the slowest vehicle).
// With -o, the rows are merged into a limit file (sim_host/compare/in_box_limit.hpp), by default
// the one `auv_sil compare` reads for that scenario: sim_host/scenarios/limits/<name>.csv.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>

#include "firmware/control/scheme.hpp"
#include "sim_host/compare/in_box_limit.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "sim_host/tools/min_time/min_time.hpp"

namespace {

using namespace auv::sim;

// Rows of `path` whose (fingerprint, vehicle) the new rows do not replace, then the new rows.
bool merge_into(const std::string& path, const std::vector<LimitRow>& add, const std::string& cmd) {
  std::vector<LimitRow> keep;
  for (const LimitRow& r : read_limit_file(path)) {
    const bool replaced = std::any_of(add.begin(), add.end(), [&](const LimitRow& a) {
      return a.fingerprint == r.fingerprint && a.vehicle == r.vehicle;
    });
    if (!replaced) keep.push_back(r);
  }
  keep.insert(keep.end(), add.begin(), add.end());
  std::stable_sort(keep.begin(), keep.end(), [](const LimitRow& a, const LimitRow& b) {
    return a.seed != b.seed ? a.seed < b.seed : a.vehicle < b.vehicle;
  });
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  std::ofstream out(path);
  out << "# In-box limit per vehicle (sim_host/tools/min_time; docs/results.md). Last written by:\n"
      << "# " << cmd << "\n"
      << limit_file_header() << "\n";
  for (const LimitRow& r : keep) out << limit_row_csv(r) << "\n";
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"auv_min_time: per-vehicle minimum-time OCP (IPOPT) inside the scenario's boxes"};
  std::string path, out_path, warm_scheme = "hierarchical_dlmpc";
  long long seed = -1, first_seed = -1;
  int seeds = 0, vehicle = 0;
  MinTimeOptions o;
  app.add_option("-s,--scenario", path, "Scenario file (TOML)")->required();
  app.add_option("--seed", seed, "Override the random seed (plant uncertainty)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seeds", seeds, "Solve seeds first-seed .. first-seed + K - 1")
      ->check(CLI::Range(1, 10000));
  app.add_option("--first-seed", first_seed, "First seed of --seeds (default 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--vehicle", vehicle, "Only this vehicle (1-based; 0: all)");
  app.add_option("--intervals", o.intervals, "Transit intervals K")->check(CLI::Range(4, 400));
  app.add_option("--substeps", o.substeps, "RK4 steps per interval")->check(CLI::Range(1, 50));
  app.add_option("--hold", o.hold, "Hold window after arrival (s)")->check(CLI::Range(0.1, 100.0));
  app.add_option("--hold-intervals", o.hold_intervals, "Intervals of the hold window")
      ->check(CLI::Range(1, 200));
  app.add_option("--max-iterations", o.max_iterations, "IPOPT iteration limit per vehicle")
      ->check(CLI::Range(10, 100000));
  app.add_option("--sign-smoothing", o.sign_smoothing,
                 "Width of tanh(nu / eps) in place of sign(nu) in the bias term (m/s, rad/s)")
      ->check(CLI::Range(1e-6, 1.0));
  std::string continuation = "1e-2";
  app.add_option("--continuation", continuation,
                 "Wider smoothing widths solved first, comma-separated, each stage starting from "
                 "the previous optimum, or 'none' (default 1e-2)");
  bool cold_multipliers = false;
  app.add_flag("--cold-multipliers", cold_multipliers,
               "Start each continuation stage from the previous point only, not its multipliers");
  app.add_option("--tol", o.tolerance, "IPOPT tol")->check(CLI::Range(1e-12, 1.0));
  app.add_option("--acceptable-tol", o.acceptable_tolerance, "IPOPT acceptable_tol")
      ->check(CLI::Range(1e-12, 1.0));
  bool newtons = false;
  app.add_flag("--forces-in-newtons", newtons,
               "Optimise the forces in N and N m from the start (default: as shares of tau_max "
               "first, in N where IPOPT stalls)");
  bool limited_memory = false;
  app.add_flag("--limited-memory", limited_memory,
               "IPOPT's limited-memory Hessian approximation instead of the Lagrangian's Hessian");
  std::string barrier = "both";
  app.add_option("--barrier", barrier,
                 "IPOPT barrier strategy per start: monotone, adaptive or both (the faster solved "
                 "answer kept)")
      ->check(CLI::IsMember({"monotone", "adaptive", "both"}));
  app.add_option("--warm-start", warm_scheme,
                 "Start IPOPT from this scheme's closed-loop run of the vehicle, or 'none' "
                 "(a straight line)");
  app.add_option("-o,--output", out_path,
                 "Merge the rows into this limit file (use 'default' for the scenario's own, "
                 "<scenario dir>/limits/<stem>.csv)");
  app.add_flag("-v,--verbose", o.verbose, "IPOPT's iteration log");
  CLI11_PARSE(app, argc, argv);
  o.scale_forces = !newtons;
  o.exact_hessian = !limited_memory;
  o.restart_multipliers = !cold_multipliers;
  o.smoothing_continuation.clear();
  if (continuation != "none") {
    std::size_t pos = 0;
    while (pos <= continuation.size()) {
      const std::size_t end = std::min(continuation.find(',', pos), continuation.size());
      const std::string item = continuation.substr(pos, end - pos);
      char* rest = nullptr;
      const double eps = std::strtod(item.c_str(), &rest);
      if (item.empty() || rest == nullptr || *rest != '\0' || !(eps > 0) || eps > 1.0) {
        std::fprintf(stderr,
                     "auv_min_time: --continuation: expected smoothing widths in (0, 1] "
                     "separated by commas, or none; got \"%s\"\n",
                     continuation.c_str());
        return 2;
      }
      o.smoothing_continuation.push_back(eps);
      pos = end + 1;
    }
  }
  if (seeds > 0 && seed >= 0) {
    std::fprintf(stderr, "auv_min_time: --seed and --seeds: give one of them\n");
    return 2;
  }
  if (first_seed >= 0 && seeds == 0) {
    std::fprintf(stderr, "auv_min_time: --first-seed needs --seeds\n");
    return 2;
  }
  auv::Scheme warm_id{};
  if (warm_scheme != "none" && !auv::parse_scheme(warm_scheme.c_str(), &warm_id)) {
    std::fprintf(stderr,
                 "auv_min_time: --warm-start: unknown scheme \"%s\"; expected one of: %s or none\n",
                 warm_scheme.c_str(), auv::kSchemeNames);
    return 2;
  }
  if (out_path == "default") out_path = limit_file_for(path);
  std::string cmd;
  for (int a = 0; a < argc; ++a) cmd += (a ? " " : "") + std::string(argv[a]);
  try {
    Scenario base = load_scenario(path);
    if (vehicle < 0 || vehicle > static_cast<int>(base.vehicles.size())) {
      std::fprintf(stderr, "auv_min_time: --vehicle: expected 0..%zu, got %d\n",
                   base.vehicles.size(), vehicle);
      return 2;
    }
    std::vector<long long> seed_list;
    if (seeds > 0) {
      for (int k = 0; k < seeds; ++k) seed_list.push_back((first_seed >= 0 ? first_seed : 1) + k);
    } else {
      seed_list.push_back(seed >= 0 ? seed : static_cast<long long>(base.seed));
    }
    bool all = true;
    for (long long sd : seed_list) {
      Scenario s = base;
      s.seed = static_cast<decltype(s.seed)>(sd);
      std::printf(
          "# %s, seed %lld: minimum time into the band (0.2 m / 0.05 rad, held %.1f s), "
          "K = %d, warm start %s\n",
          path.c_str(), sd, o.hold, o.intervals, warm_scheme.c_str());
      std::printf("%-7s %10s %10s %-12s %-12s %6s %12s %12s %12s\n", "vehicle", "t_min (s)",
                  "run (s)", "status", "start", "iter", "defect", "nu excess", "band excess");
      RunLog warm_log;
      Summary warm_sum;
      if (warm_scheme != "none") {
        Scenario w = s;
        w.scheme = warm_scheme;
        w.duration = std::min(s.duration, 90.0);
        warm_log = run_sil(w);
        warm_sum = summarize(warm_log);
      }
      double worst = 0;
      for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
        if (vehicle != 0 && static_cast<int>(i) + 1 != vehicle) continue;
        WarmStart ws;
        const bool use_warm = warm_scheme != "none" && warm_sum.vehicle_convergence_time[i] > 0 &&
                              warm_sum.vehicle_convergence_time[i] + o.hold < warm_log.t.back();
        if (use_warm) ws = warm_start_from_run(warm_log, i, warm_sum.vehicle_convergence_time[i]);
        // Each start (closed-loop run, straight line; forces scaled, then in newtons) is solved
        // with both of IPOPT's barrier strategies, which end in different local optima on some
        // vehicles; the faster solved answer is kept. Where neither solves, the next start.
        MinTimeResult r;
        std::string how;
        int iterations = 0;  // over every attempt
        for (int group = o.scale_forces ? 0 : 2; group < 4 && !r.solved; ++group) {
          const bool from_run = group % 2 == 0;
          if (from_run && !use_warm) continue;
          for (const bool monotone : {true, false}) {
            if ((monotone && barrier == "adaptive") || (!monotone && barrier == "monotone"))
              continue;
            MinTimeOptions oa = o;
            oa.scale_forces = group < 2;
            oa.monotone_barrier = monotone;
            MinTimeResult a = solve_min_time(s, i, oa, from_run ? &ws : nullptr);
            iterations += a.iterations;
            const bool better = a.solved && (!r.solved || a.time < r.time);
            if (better || r.x.empty()) {
              r = std::move(a);
              how = std::string(from_run ? "run" : "line") + (oa.scale_forces ? "" : ",N") +
                    (monotone ? ",mono" : ",adapt");
            }
          }
        }
        const MinTimeCheck c = min_time_check(s, i, r, o);
        std::printf("AUV%-4zu %10.2f %10.2f %-12s %-12s %6d %12.2e %12.2e %12.2e\n", i + 1, r.time,
                    use_warm ? ws.arrival : 0.0, r.status.c_str(), how.c_str(), iterations,
                    c.state_defect, c.velocity_excess, c.band_excess);
        std::fflush(stdout);
        all = all && r.solved;
        worst = std::max(worst, r.time);
        LimitRow row;
        row.fingerprint = limit_fingerprint(s, i);
        row.seed = sd;
        row.vehicle = i + 1;
        row.time = r.time;
        row.status = r.status;
        row.intervals = o.intervals;
        row.hold = o.hold;
        row.state_defect = c.state_defect;
        row.velocity_excess = c.velocity_excess;
        row.band_excess = c.band_excess;
        // Written after every vehicle: a long campaign stopped early keeps what it solved.
        if (!out_path.empty() && !merge_into(out_path, {row}, cmd)) {
          std::fprintf(stderr, "auv_min_time: cannot write %s\n", out_path.c_str());
          return 4;
        }
      }
      std::printf("fleet   %10.2f %s\n", worst, all ? "(slowest vehicle)" : "(not all solved)");
    }
    return all ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "auv_min_time: %s\n", e.what());
    return 2;
  }
}
