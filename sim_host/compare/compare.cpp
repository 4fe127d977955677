#include "sim_host/compare/compare.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <sstream>

#include "firmware/control/formation_controller.hpp"
#include "firmware/control/scheme.hpp"
#include "sim_host/compare/in_box_limit.hpp"
#include "sim_host/compare/input_checks.hpp"
#include "sim_host/compare/scenario_record.hpp"
#include "sim_host/compare/summary_reader.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/output/csv_log.hpp"
#include "sim_host/runner/sil_runner.hpp"

extern char** environ;

namespace auv::sim {
namespace fs = std::filesystem;
namespace {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

// Single-quote a word for a POSIX shell.
std::string shell_quote(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_-+=/.,:") == std::string::npos) {
    return w;
  }
  std::string q = "'";
  for (char c : w) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Canonical row order: (a), (b), (c), then the others by name.
int order_of(const std::string& scheme) {
  const std::vector<std::string> p = paper_schemes();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] == scheme) return static_cast<int>(i);
  }
  return 100;
}

}  // namespace

std::vector<std::string> paper_schemes() {
  return {scheme_name(Scheme::kHierarchicalDlmpc), scheme_name(Scheme::kConventionalDlmpc),
          scheme_name(Scheme::kAstasmc)};
}

std::vector<std::string> parse_scheme_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) continue;
    if (item == "a") item = scheme_name(Scheme::kHierarchicalDlmpc);
    if (item == "b") item = scheme_name(Scheme::kConventionalDlmpc);
    if (item == "c") item = scheme_name(Scheme::kAstasmc);
    Scheme s;
    if (!parse_scheme(item.c_str(), &s)) {
      throw ScenarioError("--schemes: unknown scheme \"" + item +
                          "\"; expected one of: " + std::string(kSchemeNames) + " (or a, b, c)");
    }
    if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
  }
  return out;
}

int run_compare(const CompareOptions& o, std::ostream& out, std::ostream& err) {
  // Every input is checked before the first file is written.
  Scenario base;
  std::vector<std::string> schemes = o.schemes.empty() ? paper_schemes() : o.schemes;
  std::string bad = check_scenario_path(o.scenario_path);
  if (bad.empty()) {
    try {
      base = load_scenario(o.scenario_path);
      if (o.duration > 0) base.duration = o.duration;
      if (o.seed >= 0) base.seed = static_cast<std::uint64_t>(o.seed);
      validate_scenario(base);
    } catch (const ScenarioError& e) {
      bad = e.what();
    }
  }
  if (bad.empty() && o.folder.empty()) bad = check_results_name(base);
  if (bad.empty()) bad = check_run_size(base);
  if (bad.empty() && !in_process_refusal(base).empty()) {
    bad = o.scenario_path + ": " + in_process_refusal(base);
  }
  for (std::size_t k = 0; bad.empty() && k < schemes.size(); ++k) {
    bad = check_controller_configs(base, schemes[k]);
  }
  // The in-box limit beside the scenario, if one was computed (auv_min_time -o).
  std::vector<LimitRow> limits;
  if (bad.empty()) {
    try {
      limits = read_limit_file(limit_file_for(o.scenario_path));
    } catch (const std::exception& e) {
      bad = e.what();
    }
  }
  if (!bad.empty()) {
    err << "error: " << bad << "\n";
    return kExitBadInput;
  }
  const std::vector<double> limit_times =
      limits.empty() ? std::vector<double>{} : vehicle_limits(base, limits);
  const fs::path dir = o.folder.empty() ? fs::path(o.out_root) / base.name : fs::path(o.folder);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    err << "error: cannot create " << dir.string() << ": " << ec.message() << "\n";
    return kExitCannotWrite;
  }
  ScenarioOverrides overrides;
  overrides.duration = o.duration;
  overrides.seed = o.seed;
  if (!write_scenario_record(o.scenario_path, overrides, (dir / "scenario.toml").string())) {
    err << "error: cannot write " << (dir / "scenario.toml").string() << "\n";
    return kExitCannotWrite;
  }

  std::vector<SchemeRow> rows;
  std::ostringstream timing;
  double total_wall = 0;
  const auto t_all = std::chrono::steady_clock::now();
  for (const std::string& name : schemes) {
    const fs::path sdir = dir / name;
    fs::create_directories(sdir, ec);
    Scenario s = base;
    s.scheme = name;
    RunLog log;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      RunOptions ro;
      ro.progress = !o.quiet && isatty(STDERR_FILENO);
      log = run_sil(s, ro);
    } catch (const std::exception& e) {
      err << "error: scheme " << name << ": " << e.what() << "\n";
      return kExitRunFailed;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    total_wall += wall;
    Summary sum = summarize(log);
    sum.vehicle_limit_time = limit_times;
    if (!write_run_csv((sdir / "run.csv").string(), log)) {
      err << "error: cannot write " << (sdir / "run.csv").string() << "\n";
      return 4;
    }
    std::ofstream(sdir / "summary.json")
        << summary_json(sum, s.name, name, s.seed, overrides.flags());
    rows.push_back(row_from_summary(name, sum));
    timing << name << " " << seconds_text(wall) << "\n";
    if (!o.quiet)
      out << "  " << name << ": simulated " << s.duration << " s in " << seconds_text(wall) << "\n";
  }
  const double wall_all =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  timing << "simulation total " << seconds_text(total_wall) << "\n";
  timing << "compare total (incl. CSV output) " << seconds_text(wall_all) << "\n";

  char title[256];
  std::snprintf(title, sizeof title, "Scenario '%s': %zu AUVs, %.0f s, seed %llu",
                base.name.c_str(), base.vehicles.size(), base.duration,
                static_cast<unsigned long long>(base.seed));
  {
    std::ofstream md(dir / "table.md");
    md << table_markdown(rows, title);
    std::ofstream(dir / "table.csv") << table_csv(rows);
    std::ofstream(dir / "timing.txt") << timing.str();
    if (!md) {
      err << "error: cannot write " << (dir / "table.md").string() << "\n";
      return 4;
    }
  }
  if (!o.quiet) {
    out << "\n" << table_terminal(rows, std::string(title) + " -- paper's Table 3 beside ours");
    out << "\nwall time: simulation " << seconds_text(total_wall) << ", whole compare "
        << seconds_text(wall_all) << " (one core, this machine)\n";
  }

  // Figures: the plotting script is optional; a missing Python or matplotlib is reported,
  // never fatal.
  if (o.plots) {
    std::string reason;
    if (o.plot_script.empty() || !fs::exists(o.plot_script)) {
      reason = "plot script not found (" + o.plot_script + ")";
    } else if (access(o.python.c_str(), X_OK) != 0) {
      reason = o.python + " not found";
    } else {
      const std::string cmd = shell_quote(o.python) + " " + shell_quote(o.plot_script) + " " +
                              shell_quote(dir.string()) + (o.quiet ? " --quiet" : "");
      out.flush();  // the script writes to the same terminal: keep the order
      const int rc = std::system(cmd.c_str());
      if (rc != 0) {
        reason = "the plot script failed (exit status " +
                 std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) + "; see its message above)";
      }
    }
    if (!reason.empty()) {
      out << "figures: not produced: " << reason << ". The table above is complete.\n";
    } else if (!o.quiet) {
      out << "figures: " << (dir / "figures").string() << "/\n";
    }
  } else if (!o.quiet) {
    out << "figures: skipped (--no-plots)\n";
  }
  if (!o.quiet)
    out << "results: " << dir.string()
        << "/{table.md,table.csv,<scheme>/run.csv,<scheme>/summary.json}\n";
  return 0;
}

namespace {

std::vector<std::string> seed_command(const MonteCarloOptions& o, long long seed,
                                      const fs::path& dir) {
  char name[32];
  std::snprintf(name, sizeof name, "seed_%04lld", seed);
  std::vector<std::string> argv = {
      o.self,       "compare",
      "--scenario", fs::absolute(o.base.scenario_path).string(),
      "--seed",     std::to_string(seed),
      "--folder",   (dir / name).string(),
      "--only",     join(o.base.schemes.empty() ? paper_schemes() : o.base.schemes, ","),
      "--no-plots", "--quiet"};
  if (o.base.duration > 0) {
    char d[32];
    std::snprintf(d, sizeof d, "%.17g", o.base.duration);
    argv.push_back("--duration");
    argv.push_back(d);
  }
  return argv;
}

}  // namespace

int run_montecarlo(const MonteCarloOptions& o, std::ostream& out, std::ostream& err) {
  Scenario base;
  std::string bad = check_scenario_path(o.base.scenario_path);
  if (bad.empty()) {
    try {
      base = load_scenario(o.base.scenario_path);
      if (o.base.duration > 0) base.duration = o.base.duration;
      validate_scenario(base);
    } catch (const ScenarioError& e) {
      bad = e.what();
    }
  }
  if (bad.empty() && o.base.folder.empty()) bad = check_results_name(base);
  if (bad.empty()) bad = check_run_size(base);
  if (bad.empty() && !in_process_refusal(base).empty()) {
    bad = o.base.scenario_path + ": " + in_process_refusal(base);
  }
  if (bad.empty() && (o.seeds < 1 || o.jobs < 1)) bad = "--seeds and -j must be >= 1";
  if (bad.empty() &&
      (o.first_seed < 0 || o.first_seed > std::numeric_limits<long long>::max() - (o.seeds - 1))) {
    bad = "--first-seed: the seeds " + std::to_string(o.first_seed) + " + 0.." +
          std::to_string(o.seeds - 1) + " leave [0, 9223372036854775807]";
  }
  const std::vector<std::string> schemes =
      o.base.schemes.empty() ? paper_schemes() : o.base.schemes;
  for (std::size_t k = 0; bad.empty() && k < schemes.size(); ++k) {
    bad = check_controller_configs(base, schemes[k]);
  }
  if (!bad.empty()) {
    err << "error: " << bad << "\n";
    return kExitBadInput;
  }
  const fs::path dir = o.base.folder.empty()
                           ? fs::absolute(fs::path(o.base.out_root) / (base.name + "_mc"))
                           : fs::absolute(o.base.folder);
  std::vector<std::vector<std::string>> jobs;
  for (int k = 0; k < o.seeds; ++k) jobs.push_back(seed_command(o, o.first_seed + k, dir));

  if (o.emit_commands) {
    for (const auto& argv : jobs) {
      std::string line;
      for (const std::string& a : argv) line += (line.empty() ? "" : " ") + shell_quote(a);
      out << line << "\n";
    }
    return 0;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    err << "error: cannot create " << dir.string() << ": " << ec.message() << "\n";
    return 4;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t next = 0, running = 0, failed = 0;
  std::map<pid_t, std::size_t> pids;
  while (next < jobs.size() || running > 0) {
    while (running < static_cast<std::size_t>(o.jobs) && next < jobs.size()) {
      std::vector<char*> argv;
      for (std::string& a : jobs[next]) argv.push_back(a.data());
      argv.push_back(nullptr);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
      if (rc != 0) {
        err << "error: cannot start " << argv[0] << ": " << std::strerror(rc) << "\n";
        ++failed;
      } else {
        pids[pid] = next;
        ++running;
      }
      ++next;
    }
    if (running == 0) break;
    int status = 0;
    const pid_t done = waitpid(-1, &status, 0);
    if (done < 0) break;
    auto it = pids.find(done);
    if (it == pids.end()) continue;
    --running;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      ++failed;
      err << "error: seed job " << (o.first_seed + static_cast<long long>(it->second))
          << " failed (status " << status << ")\n";
    }
    pids.erase(it);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.base.quiet) {
    out << "Monte Carlo: " << jobs.size() << " seeds, " << o.jobs << " parallel processes, "
        << seconds_text(wall) << " wall\n";
  }
  const int merged = run_merge(dir.string(), o.base.quiet, out, err);
  if (failed > 0) return 3;
  return merged;
}

std::vector<SchemeRow> merge_directory(const std::string& dir, std::size_t* seeds_found) {
  std::vector<fs::path> seed_dirs;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && e.path().filename().string().rfind("seed_", 0) == 0) {
      seed_dirs.push_back(e.path());
    }
  }
  std::sort(seed_dirs.begin(), seed_dirs.end());
  std::map<std::string, std::vector<SchemeRow>> per_scheme;
  for (const fs::path& sd : seed_dirs) {
    for (const auto& e : fs::directory_iterator(sd)) {
      const fs::path f = e.path() / "summary.json";
      if (!e.is_directory() || !fs::exists(f)) continue;
      SchemeRow r = read_summary_row(f.string());
      per_scheme[r.scheme].push_back(std::move(r));
    }
  }
  std::vector<std::string> names;
  for (const auto& kv : per_scheme) names.push_back(kv.first);
  std::stable_sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return order_of(a) != order_of(b) ? order_of(a) < order_of(b) : a < b;
  });
  std::vector<SchemeRow> rows;
  for (const std::string& n : names) rows.push_back(merge_rows(n, per_scheme[n]));
  if (seeds_found != nullptr) *seeds_found = seed_dirs.size();
  return rows;
}

int run_merge(const std::string& dir, bool quiet, std::ostream& out, std::ostream& err) {
  std::vector<SchemeRow> rows;
  std::size_t seeds = 0;
  try {
    rows = merge_directory(dir, &seeds);
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 4;
  }
  if (rows.empty()) {
    err << "error: " << dir << ": no seed_*/<scheme>/summary.json to merge\n";
    return 4;
  }
  const std::string title = "Monte Carlo over " + std::to_string(seeds) + " seeds (" +
                            fs::path(dir).filename().string() + ")";
  std::ofstream(fs::path(dir) / "mc_table.md") << table_markdown(rows, title);
  std::ofstream(fs::path(dir) / "mc_table.csv") << table_csv(rows);
  if (!quiet) {
    out << "\n" << table_terminal(rows, title + " -- paper's Table 3 beside ours");
    out << "merged table: " << (fs::path(dir) / "mc_table.md").string() << "\n";
  }
  return 0;
}

}  // namespace auv::sim
