#include "sim_host/compare/input_checks.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "firmware/control/formation_controller.hpp"
#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {
namespace fs = std::filesystem;

std::string check_scenario_path(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (path.empty()) return "--scenario: empty path; expected a scenario file (TOML)";
  if (!fs::exists(st)) return "--scenario " + path + ": no such file";
  if (fs::is_directory(st)) {
    return "--scenario " + path + ": is a folder; expected a scenario file (TOML)";
  }
  if (!fs::is_regular_file(st)) {
    return "--scenario " + path + ": not a regular file; expected a scenario file (TOML)";
  }
  if (!std::ifstream(path)) return "--scenario " + path + ": cannot be read";
  return "";
}

std::string parse_duration_flag(const std::string& flag, const std::string& text, double* seconds) {
  const std::string expected = "; expected a finite number of seconds > 0";
  const char* b = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(b, &end);
  if (text.empty() || end == b || *end != '\0') {
    return flag + ": \"" + text + "\" is not a number" + expected;
  }
  if (!std::isfinite(v) || errno == ERANGE || !(v > 0)) {
    return flag + ": " + text + " is out of range" + expected;
  }
  *seconds = v;
  return "";
}

std::string parse_seed_flag(const std::string& flag, const std::string& text, std::uint64_t* seed) {
  const std::string expected = "; expected an integer in [0, 9223372036854775807]";
  if (text.empty() || text.size() > 19 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return flag + ": \"" + text + "\" is not a valid seed" + expected;
  }
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE || v > 9223372036854775807ULL) {
    return flag + ": " + text + " is out of range" + expected;
  }
  *seed = static_cast<std::uint64_t>(v);
  return "";
}

std::string check_results_name(const Scenario& s) {
  const std::string& n = s.name;
  const bool plain =
      !n.empty() && n.size() <= 100 && n[0] != '.' &&
      n.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.+-") ==
          std::string::npos;
  if (plain) return "";
  return s.file + ": field 'scenario.name': \"" + n +
         "\" cannot name a results folder; expected 1 to 100 characters from A-Z a-z 0-9 _ . + "
         "- not starting with '.'";
}

namespace {

double bytes_per_instant(const Scenario& s) {
  return static_cast<double>(sizeof(double) + sizeof(std::vector<VehicleSample>)) +
         static_cast<double>(s.vehicles.size()) * static_cast<double>(sizeof(VehicleSample));
}

}  // namespace

double run_log_bytes(const Scenario& s) {
  return (std::floor(s.duration / s.control_period) + 1.0) * bytes_per_instant(s);
}

std::string check_run_size(const Scenario& s) {
  const double bytes = run_log_bytes(s);
  if (std::isfinite(bytes) && bytes <= kMaxRunLogBytes) return "";
  const double gib = 1024.0 * 1024.0 * 1024.0;
  const double max_duration =
      std::floor((kMaxRunLogBytes / bytes_per_instant(s) - 1.0) * s.control_period);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: field 'scenario.duration' (or --duration): a run of %.6g s with %zu "
                "vehicles every %.6g s would hold %.3g GiB of log in memory; expected at most "
                "%.0f GiB, i.e. duration <= %.0f s for this scenario",
                s.file.c_str(), s.duration, s.vehicles.size(), s.control_period, bytes / gib,
                kMaxRunLogBytes / gib, max_duration);
  return buf;
}

std::string check_controller_configs(const Scenario& s, const std::string& scheme) {
  Scenario probe = s;
  probe.scheme = scheme;
  // A controller holds its solver workspaces (tens of KiB): not on the stack.
  auto c = std::make_unique<FormationController>();
  for (std::size_t i = 0; i < probe.vehicles.size(); ++i) {
    std::string prefix =
        s.file + ": scheme " + scheme + ", vehicle " + std::to_string(i + 1) + ": ";
    ControllerConfig cfg;
    try {
      cfg = controller_config(probe, i);
    } catch (const std::exception& e) {
      return prefix + e.what();
    }
    const Status st = c->configure(cfg);
    if (st != Status::kOk) {
      return prefix + "the controller rejects its configuration (" + to_string(st) + ")";
    }
  }
  return "";
}

}  // namespace auv::sim
