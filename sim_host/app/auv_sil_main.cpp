// auv_sil: runs a scenario in the in-process, lockstep SIL and writes its results.
//
//   auv_sil --scenario sim_host/scenarios/paper.toml --out results/paper
//
// Writes <out>/<scheme>/run.csv and summary.json, prints the summary with its definitions.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "sim_host/metrics/metrics.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

int main(int argc, char** argv) {
  CLI::App app{"auv_sil: lockstep software-in-the-loop run of the AUV formation controller"};
  std::string scenario_path;
  std::string out_dir = "results";
  std::string scheme;
  double duration = -1;
  long long seed = -1;
  bool quiet = false;
  app.add_option("-s,--scenario", scenario_path, "Scenario file (TOML)")->required();
  app.add_option("-o,--out", out_dir, "Results folder (created)")->capture_default_str();
  app.add_option("--scheme", scheme, "Override the scenario's controller scheme");
  app.add_option("--duration", duration, "Override the run length (s)");
  app.add_option("--seed", seed, "Override the random seed");
  app.add_flag("-q,--quiet", quiet, "Print only errors");
  CLI11_PARSE(app, argc, argv);

  auv::sim::Scenario s;
  try {
    s = auv::sim::load_scenario(scenario_path);
    if (!scheme.empty()) s.scheme = scheme;
    if (duration > 0) s.duration = duration;
    if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
    auv::sim::validate_scenario(s);
  } catch (const auv::sim::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }

  auv::sim::RunOptions opt;
  opt.progress = !quiet && isatty(STDERR_FILENO);
  auv::sim::RunLog log;
  try {
    log = auv::sim::run_sil(s, opt);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 3;
  }
  const auv::sim::Summary sum = auv::sim::summarize(log);

  const std::filesystem::path dir = std::filesystem::path(out_dir) / s.scheme;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "error: cannot create " << dir << ": " << ec.message() << "\n";
    return 4;
  }
  if (!auv::sim::write_run_csv((dir / "run.csv").string(), log)) {
    std::cerr << "error: cannot write " << (dir / "run.csv") << "\n";
    return 4;
  }
  std::ofstream(dir / "summary.json") << auv::sim::summary_json(sum, s.name, s.scheme);
  if (!quiet) {
    std::cout << auv::sim::format_summary(sum,
                                          "scenario '" + s.name + "', scheme '" + s.scheme + "', " +
                                              std::to_string(s.vehicles.size()) + " vehicles, " +
                                              std::to_string(static_cast<int>(s.duration)) + " s");
    std::cout << "  results written to    " << dir.string() << "/{run.csv,summary.json}\n";
  }
  return 0;
}
