// auv_sil: runs scenarios in the in-process, lockstep SIL and writes their results.
//
//   auv_sil --scenario sim_host/scenarios/paper.toml --out results/paper   (one scheme, as before)
//   auv_sil run --scenario ... [--scheme NAME]                             (same, as a subcommand)
//   auv_sil compare --scenario sim_host/scenarios/paper.toml               (schemes a, b, c + table
//                                                                           + figures)
//   auv_sil montecarlo --scenario ... --seeds 16 -j 2 [--emit-commands]
//   auv_sil merge results/harder_sea_mc                                    (median / worst table)
//
// See docs/results.md for the results layout and campaign recipes, docs/scenario.md for the
// exit codes (also in --help).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "sim_host/compare/compare.hpp"
#include "sim_host/compare/input_checks.hpp"
#include "sim_host/compare/scenario_record.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

#ifndef AUV_SOURCE_DIR
#define AUV_SOURCE_DIR "."
#endif

namespace {

constexpr const char* kExitCodes =
    "Exit codes: 0 done; 2 bad input (a flag, the scenario file or one of its fields; the\n"
    "message names it and what was expected; nothing is written); 3 a run failed; 4 the\n"
    "results could not be written.";

struct RunArgs {
  std::string scenario_path;
  std::string out_dir = "results";
  std::string scheme;
  std::string duration;  // as given; checked by parse_duration_flag
  std::string seed;      // as given; checked by parse_seed_flag
  bool quiet = false;
};

bool given(const CLI::App& app, const char* name) {
  const CLI::Option* o = app.get_option_no_throw(name);
  return o != nullptr && o->count() > 0;
}

// The --duration / --seed overrides, if given: false after printing the error.
bool parse_overrides(const CLI::App& app, const std::string& duration, const std::string& seed,
                     double* duration_out, long long* seed_out) {
  std::string bad;
  if (given(app, "--duration")) {
    bad = auv::sim::parse_duration_flag("--duration", duration, duration_out);
  }
  std::uint64_t v = 0;
  if (bad.empty() && given(app, "--seed")) {
    bad = auv::sim::parse_seed_flag("--seed", seed, &v);
    if (bad.empty()) *seed_out = static_cast<long long>(v);
  }
  if (bad.empty()) return true;
  std::cerr << "error: " << bad << "\n";
  return false;
}

int run_single(const CLI::App& app, const RunArgs& a) {
  double duration = -1;
  long long seed = -1;
  if (!parse_overrides(app, a.duration, a.seed, &duration, &seed)) return auv::sim::kExitBadInput;
  auv::sim::Scenario s;
  std::string bad = auv::sim::check_scenario_path(a.scenario_path);
  if (bad.empty()) {
    try {
      s = auv::sim::load_scenario(a.scenario_path);
      if (!a.scheme.empty()) s.scheme = a.scheme;
      if (duration > 0) s.duration = duration;
      if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
      auv::sim::validate_scenario(s);
    } catch (const auv::sim::ScenarioError& e) {
      bad = e.what();
    }
  }
  if (bad.empty()) bad = auv::sim::check_run_size(s);
  if (bad.empty()) bad = auv::sim::check_controller_configs(s, s.scheme);
  if (!bad.empty()) {
    std::cerr << "error: " << bad << "\n";
    return auv::sim::kExitBadInput;
  }

  auv::sim::RunOptions opt;
  opt.progress = !a.quiet && isatty(STDERR_FILENO);
  auv::sim::RunLog log;
  try {
    log = auv::sim::run_sil(s, opt);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return auv::sim::kExitRunFailed;
  }
  const auv::sim::Summary sum = auv::sim::summarize(log);

  const std::filesystem::path dir = std::filesystem::path(a.out_dir) / s.scheme;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "error: cannot create " << dir << ": " << ec.message() << "\n";
    return auv::sim::kExitCannotWrite;
  }
  if (!auv::sim::write_run_csv((dir / "run.csv").string(), log)) {
    std::cerr << "error: cannot write " << (dir / "run.csv") << "\n";
    return auv::sim::kExitCannotWrite;
  }
  auv::sim::ScenarioOverrides overrides;
  overrides.duration = duration;
  overrides.seed = seed;
  std::ofstream(dir / "summary.json")
      << auv::sim::summary_json(sum, s.name, s.scheme, s.seed, overrides.flags());
  if (!a.quiet) {
    std::cout << auv::sim::format_summary(sum,
                                          "scenario '" + s.name + "', scheme '" + s.scheme + "', " +
                                              std::to_string(s.vehicles.size()) + " vehicles, " +
                                              std::to_string(static_cast<int>(s.duration)) + " s");
    std::cout << "  results written to    " << dir.string() << "/{run.csv,summary.json}\n";
  }
  return 0;
}

void add_run_options(CLI::App* app, RunArgs* a, bool required) {
  auto* opt = app->add_option("-s,--scenario", a->scenario_path, "Scenario file (TOML)");
  if (required) opt->required();
  app->add_option("-o,--out", a->out_dir, "Results folder (created)")->capture_default_str();
  app->add_option("--scheme", a->scheme, "Override the scenario's controller scheme");
  app->add_option("--duration", a->duration, "Override the run length (s, finite, > 0)");
  app->add_option("--seed", a->seed, "Override the random seed (0 .. 2^63-1)");
  app->add_flag("-q,--quiet", a->quiet, "Print only errors");
}

// The compare options shared by `compare` and `montecarlo`.
void add_compare_options(CLI::App* app, auv::sim::CompareOptions* c, std::string* extra,
                         std::string* only, std::string* duration) {
  app->add_option("-s,--scenario", c->scenario_path, "Scenario file (TOML)")->required();
  app->add_option("--schemes", *extra,
                  "More schemes to run besides (a), (b), (c), comma-separated (e.g. backstepping)");
  app->add_option("--only", *only,
                  "Run exactly these schemes instead (comma-separated names or a, b, c)");
  app->add_option("--duration", *duration, "Override the run length (s, finite, > 0)");
  app->add_flag("-q,--quiet", c->quiet, "Print only errors");
}

std::string self_path(const char* argv0) {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n > 0) return std::string(buf, static_cast<std::size_t>(n));
  return std::filesystem::absolute(argv0).string();
}

bool resolve_schemes(auv::sim::CompareOptions* c, const std::string& extra,
                     const std::string& only) {
  try {
    if (!only.empty()) {
      c->schemes = auv::sim::parse_scheme_list(only);
    } else {
      c->schemes = auv::sim::paper_schemes();
      for (const std::string& s : auv::sim::parse_scheme_list(extra)) {
        if (std::find(c->schemes.begin(), c->schemes.end(), s) == c->schemes.end()) {
          c->schemes.push_back(s);
        }
      }
    }
  } catch (const auv::sim::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"auv_sil: lockstep software-in-the-loop runs of the AUV formation controller"};
  app.require_subcommand(0, 1);
  app.footer(kExitCodes);

  RunArgs top;
  add_run_options(&app, &top, false);

  RunArgs run_args;
  CLI::App* run = app.add_subcommand("run", "Run one scenario with one scheme");
  add_run_options(run, &run_args, true);

  auv::sim::CompareOptions cmp;
  std::string cmp_extra, cmp_only, cmp_duration, cmp_seed;
  bool cmp_no_plots = false;
  CLI::App* compare =
      app.add_subcommand("compare", "Run a scenario for schemes (a), (b), (c): table + figures");
  add_compare_options(compare, &cmp, &cmp_extra, &cmp_only, &cmp_duration);
  compare->add_option("-o,--out", cmp.out_root, "Results root; writes <out>/<scenario name>/")
      ->capture_default_str();
  compare->add_option("--folder", cmp.folder, "Exact results folder (overrides --out)");
  compare->add_option("--seed", cmp_seed, "Override the random seed (0 .. 2^63-1)");
  compare->add_flag("--no-plots", cmp_no_plots, "Do not call the plotting script");
  cmp.plot_script = std::string(AUV_SOURCE_DIR) + "/scripts/plot_results.py";
  compare->add_option("--plot-script", cmp.plot_script, "Plotting script")->capture_default_str();
  compare->add_option("--python", cmp.python, "Python with matplotlib")->capture_default_str();

  auv::sim::MonteCarloOptions mc;
  std::string mc_extra, mc_only, mc_duration, mc_first_seed = std::to_string(mc.first_seed);
  CLI::App* montecarlo = app.add_subcommand(
      "montecarlo", "K seeds of a scenario in parallel processes, then the median/worst table");
  add_compare_options(montecarlo, &mc.base, &mc_extra, &mc_only, &mc_duration);
  montecarlo
      ->add_option("-o,--out", mc.base.out_root,
                   "Results root; writes <out>/<scenario name>_mc/seed_NNNN/")
      ->capture_default_str();
  montecarlo->add_option("--folder", mc.base.folder, "Exact campaign folder (overrides --out)");
  montecarlo->add_option("-k,--seeds", mc.seeds, "Number of seeds K")->capture_default_str();
  montecarlo->add_option("--first-seed", mc_first_seed, "First seed")->capture_default_str();
  montecarlo->add_option("-j,--jobs", mc.jobs, "Parallel processes")->capture_default_str();
  montecarlo->add_flag("--emit-commands", mc.emit_commands,
                       "Print one command per seed (for GNU parallel / Slurm) and exit");

  std::string merge_dir;
  bool merge_quiet = false;
  CLI::App* merge =
      app.add_subcommand("merge", "Build the Monte Carlo table from seed_*/<scheme>/summary.json");
  merge->add_option("folder", merge_dir, "Campaign folder")->required();
  merge->add_flag("-q,--quiet", merge_quiet, "Print only errors");

  // A malformed command line is bad input too (CLI11's own codes would be 100-120).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? auv::sim::kExitOk : auv::sim::kExitBadInput;
  }

  if (*run) return run_single(*run, run_args);
  if (*compare) {
    if (!resolve_schemes(&cmp, cmp_extra, cmp_only)) return auv::sim::kExitBadInput;
    if (!parse_overrides(*compare, cmp_duration, cmp_seed, &cmp.duration, &cmp.seed)) {
      return auv::sim::kExitBadInput;
    }
    cmp.plots = !cmp_no_plots;
    return auv::sim::run_compare(cmp, std::cout, std::cerr);
  }
  if (*montecarlo) {
    if (!resolve_schemes(&mc.base, mc_extra, mc_only)) return auv::sim::kExitBadInput;
    long long unused_seed = -1;
    if (!parse_overrides(*montecarlo, mc_duration, "", &mc.base.duration, &unused_seed)) {
      return auv::sim::kExitBadInput;
    }
    std::uint64_t first = 0;
    const std::string bad = auv::sim::parse_seed_flag("--first-seed", mc_first_seed, &first);
    if (!bad.empty()) {
      std::cerr << "error: " << bad << "\n";
      return auv::sim::kExitBadInput;
    }
    mc.first_seed = static_cast<long long>(first);
    mc.self = self_path(argv[0]);
    return auv::sim::run_montecarlo(mc, std::cout, std::cerr);
  }
  if (*merge) return auv::sim::run_merge(merge_dir, merge_quiet, std::cout, std::cerr);
  if (top.scenario_path.empty()) {
    std::cerr << app.help();
    return auv::sim::kExitBadInput;
  }
  return run_single(app, top);
}
