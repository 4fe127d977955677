// `auv_sil compare` and `auv_sil montecarlo`: run one scenario for several control schemes,
// write a results folder (per-scheme run.csv + summary.json, table.md/.csv, figures), and the
// Monte Carlo campaign over seeds (parallel processes, or a command list for GNU parallel /
// Slurm) with its merge step. Layout and commands: docs/results.md.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "sim_host/compare/metric_table.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// The paper's three schemes (a), (b), (c), in that order.
std::vector<std::string> paper_schemes();

// Parses a comma-separated list of scheme names or the aliases a, b, c. Throws ScenarioError
// ("--schemes: unknown scheme ...; expected one of ...") for an unknown name.
std::vector<std::string> parse_scheme_list(const std::string& list);

struct CompareOptions {
  std::string scenario_path;
  std::string out_root = "results";  // folder = out_root/<scenario name> unless `folder` set
  std::string folder;                // exact results folder (Monte Carlo seeds)
  std::vector<std::string> schemes;  // default: paper_schemes()
  double duration = -1;              // > 0: override (the CLI refuses other given values)
  long long seed = -1;               // >= 0: override (the CLI refuses other given values)
  bool plots = true;
  bool quiet = false;
  std::string plot_script;  // scripts/plot_results.py
  std::string python = "/usr/bin/python3";
};

// Returns the process exit code (sim_host/compare/input_checks.hpp): 0 done; 2 bad scenario
// file, field, override or scheme (checked before anything is written); 3 a run failed;
// 4 cannot write the results.
int run_compare(const CompareOptions& o, std::ostream& out, std::ostream& err);

struct MonteCarloOptions {
  CompareOptions base;  // scenario, schemes, duration; folder/seed/plots are set per seed
  int seeds = 8;        // K
  long long first_seed = 1;
  int jobs = 1;  // -j N parallel processes
  bool emit_commands = false;
  std::string self;  // path of this executable (argv[0] resolved)
};

int run_montecarlo(const MonteCarloOptions& o, std::ostream& out, std::ostream& err);

// Builds the median / worst table from <dir>/seed_*/<scheme>/summary.json; writes
// <dir>/mc_table.md and mc_table.csv. Returns the exit code (4: nothing to merge / unreadable).
int run_merge(const std::string& dir, bool quiet, std::ostream& out, std::ostream& err);

// The merge's rows, for tests: one per scheme found, in paper order then by name.
std::vector<SchemeRow> merge_directory(const std::string& dir, std::size_t* seeds_found);

}  // namespace auv::sim
